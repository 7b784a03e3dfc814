// Device problems (docs/hardening.md): no OpenCL platform, a failing kernel build, and a device
// without double precision.
#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>

#include "devices.hpp"        // private: all_opencl_devices
#include "program_cache.hpp"  // private: cached_program
#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

namespace fs = std::filesystem;

class DeviceFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("phongcl_device_faults_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "empty");
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
};

TEST_F(DeviceFaults, NoPlatformSaysWhatToInstall) {
  // The ICD loader finds platforms through the files in OCL_ICD_VENDORS (and the list in
  // OCL_ICD_FILENAMES): an empty directory and no list is a machine without OpenCL.
  const std::string env = "env -u OCL_ICD_FILENAMES OCL_ICD_VENDORS=" + (dir_ / "empty").string();
  for (const std::string& command :
       {std::string("info"), "demo --out " + (dir_ / "demo.png").string()}) {
    const ToolResult result = run_tool(command, dir_, env);
    EXPECT_EQ(result.exit_code, 1) << command << "\n" << result.err;
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_NE(result.err.find("no OpenCL device found"), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("apt-get install pocl-opencl-icd"), std::string::npos) << result.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "demo.png"));
}

// Out of file descriptors the ICD loader loads no driver: the message says so, not that
// one should be installed.
TEST_F(DeviceFaults, TooFewFileDescriptorsAreNamed) {
#ifdef __SANITIZE_ADDRESS__
  // With 4 descriptors the sanitizers' own runtime reports a false vptr error in the tool's
  // std::thread (seen under scripts/sanitize.sh only); the plain build runs this test.
  GTEST_SKIP() << "not under AddressSanitizer and UBSan (their runtime needs descriptors)";
#endif
  // Descriptors the test runner left open (ctest keeps one) closed first, so that 4 is
  // the tool's own three and one more.
  const ToolResult result =
      run_tool("info", dir_,
               "sh -c 'for fd in 3 4 5 6 7 8 9; do eval \"exec $fd>&-\"; done; "
               "exec prlimit --nofile=4 \"$0\" \"$@\"'");
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  EXPECT_NE(result.err.find("Too many open files; the limit is 4 open files"), std::string::npos)
      << result.err;
  EXPECT_EQ(result.err.find("install"), std::string::npos) << result.err;
}

TEST_F(DeviceFaults, KernelBuildFailureCarriesTheBuildLog) {
  const cl::Device device = all_opencl_devices().at(std::size_t(shared_context().device().index));
  const char* const broken = "kernel void broken(global float* out) { out[0] = undeclared; }";
  try {
    cached_program(device, broken, "-cl-std=CL1.2");
    FAIL() << "the broken program built";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), CL_BUILD_PROGRAM_FAILURE);
    EXPECT_NE(e.build_log().find("undeclared"), std::string::npos) << e.build_log();
    const std::string message = e.what();
    EXPECT_NE(message.find("CL_BUILD_PROGRAM_FAILURE; build log:"), std::string::npos) << message;
    EXPECT_NE(message.find(e.build_log()), std::string::npos) << message;
  }
}

// What the kernel compiler prints itself (PoCL's clang: "137 warnings generated." on a cold
// cache) goes to the build log file, not to the terminal.
TEST_F(DeviceFaults, KernelCompilerOutputGoesToTheBuildLogNotToStderr) {
  const cl::Device device = all_opencl_devices().at(std::size_t(shared_context().device().index));
  static const char source[] =
      "#warning phongcl_compiler_chatter\nkernel void chatty(global float* out) { out[0] = 1; }";
  // Options of this run's own, so that PoCL's kernel cache has never seen the build.
  const std::string options = "-cl-std=CL1.2 -DPHONGCL_RUN=" + std::to_string(::getpid()) + "_" +
                              std::to_string(std::time(nullptr));
  const fs::path log = dir_ / "build.log", printed = dir_ / "stderr.txt";
  ASSERT_EQ(::setenv("PHONGCL_BUILD_LOG", log.c_str(), 1), 0);
  std::fflush(stderr);
  const int saved = ::dup(2);
  const int capture = ::open(printed.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(::dup2(capture, 2), 0);
  cached_program(device, source, options);
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  ::close(capture);
  ::unsetenv("PHONGCL_BUILD_LOG");
  EXPECT_EQ(file_bytes(printed), "");
  const std::string logged = file_bytes(log);
  // PoCL puts the warning itself in the build log and prints its count.
  EXPECT_NE(logged.find("1 warning generated."), std::string::npos) << logged;
  EXPECT_NE(logged.find("kernel build with options '" + options + "'"), std::string::npos)
      << logged;
}

TEST_F(DeviceFaults, ReferenceNeedsFp64AndTheOtherModesDoNot) {
  // The shim (no_fp64_shim.cpp, preloaded) removes cl_khr_fp64 from every device's extension
  // list, which is what a device without double precision reports.
  const std::string env = std::string("ASAN_OPTIONS=$ASAN_OPTIONS:verify_asan_link_order=0 ") +
                          "LD_PRELOAD=" + PHONGCL_NO_FP64_SHIM;
  const ToolResult info = run_tool("info", dir_, env);
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("no fp64"), std::string::npos) << info.out;

  const std::string out = (dir_ / "demo.exr").string();
  const ToolResult reference = run_tool("demo --mode reference --out " + out, dir_, env);
  EXPECT_EQ(reference.exit_code, 1);
  EXPECT_EQ(std::count(reference.err.begin(), reference.err.end(), '\n'), 1) << reference.err;
  EXPECT_NE(reference.err.find("mode reference needs double precision (cl_khr_fp64)"),
            std::string::npos)
      << reference.err;
  EXPECT_FALSE(fs::exists(out));
  for (const char* mode : {"precise", "fast"}) {
    const ToolResult result =
        run_tool(std::string("demo --mode ") + mode + " --out " + out, dir_, env);
    EXPECT_EQ(result.exit_code, 0) << mode << ": " << result.err;
    EXPECT_TRUE(fs::exists(out)) << mode;
    fs::remove(out);
  }
}

TEST_F(DeviceFaults, ADeviceWithSmallBuffersShadesInBandsWithTheSameBytes) {
  // The shim makes CL_DEVICE_MAX_MEM_ALLOC_SIZE 1 MiB; the demo's output (1200 x 560, three
  // planes) needs 7.7 MiB in one buffer, so it is shaded in bands of 64 rows, and the file
  // is the same bytes as one shade's. At 100 kB not even 16 rows fit: refused, one line.
  const std::string shim = std::string("ASAN_OPTIONS=$ASAN_OPTIONS:verify_asan_link_order=0 ") +
                           "LD_PRELOAD=" + PHONGCL_NO_FP64_SHIM;
  const std::string one = (dir_ / "one.exr").string(), banded = (dir_ / "banded.exr").string();
  const std::string g = (dir_ / "g.exr").string(), s = (dir_ / "s.json").string();
  ASSERT_EQ(
      run_tool("demo --out " + one + " --gbuffer-out " + g + " --scene-out " + s, dir_).exit_code,
      0);
  const ToolResult result =
      run_tool("render --gbuffer " + g + " --scene " + s + " --out " + banded + " --stats", dir_,
               "PHONGCL_SHIM_MAX_ALLOC_BYTES=1048576 " + shim);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.err.find("in 9 bands of rows"), std::string::npos) << result.err;
  EXPECT_EQ(file_bytes(one), file_bytes(banded));

  const std::string out = (dir_ / "refused.exr").string();
  const ToolResult refused = run_tool("render --gbuffer " + g + " --scene " + s + " --out " + out,
                                      dir_, "PHONGCL_SHIM_MAX_ALLOC_BYTES=100000 " + shim);
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  EXPECT_NE(refused.err.find("g.exr (1200 x 16): the output needs one device buffer of 1 MiB, "
                             "more than device 0's largest (1 MiB, CL_DEVICE_MAX_MEM_ALLOC_SIZE)"),
            std::string::npos)
      << refused.err;
  EXPECT_FALSE(fs::exists(out));
}

// PoCL pins worker i to CPU i under POCL_AFFINITY=1 and aborts the process where it cannot:
// phongcl sets it only where every online CPU is the process's to run on.
TEST(PoclPinning, IsSafeOnlyWhereEveryOnlineCpuIsAllowed) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  CPU_SET(0, &allowed);
  CPU_SET(1, &allowed);
  EXPECT_TRUE(pocl_pinning_is_safe(2, allowed));
  EXPECT_FALSE(pocl_pinning_is_safe(3, allowed));  // CPU 2 is online but not allowed
  EXPECT_FALSE(pocl_pinning_is_safe(0, allowed));
  CPU_CLR(0, &allowed);
  EXPECT_FALSE(pocl_pinning_is_safe(2, allowed));  // taskset -c 1
}

// The tool says where the workers run; a process held to some CPUs (taskset) keeps
// them there, and the user's own setting stands.
TEST_F(DeviceFaults, PoclWorkersArePinnedOnlyWhereEveryCpuIsTheProcesss) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  ASSERT_EQ(sched_getaffinity(0, sizeof allowed, &allowed), 0);
  const std::string clean =
      "env -u POCL_AFFINITY -u POCL_MAX_PTHREAD_COUNT -u POCL_PTHREAD_MIN_THREADS";
  if (pocl_pinning_is_safe(sysconf(_SC_NPROCESSORS_ONLN), allowed)) {
    const ToolResult pinned = run_tool("info", dir_, clean);
    EXPECT_NE(pinned.out.find("worker threads: pinned one to a CPU"), std::string::npos)
        << pinned.out;
  }
  if (sysconf(_SC_NPROCESSORS_ONLN) >= 2 && CPU_ISSET(1, &allowed)) {
    const ToolResult held = run_tool("info", dir_, clean + " taskset -c 1");
    EXPECT_NE(held.out.find("worker threads: not pinned"), std::string::npos) << held.out;
    const std::string out = (dir_ / "o.png").string();
    EXPECT_EQ(run_tool("demo --out " + out, dir_, clean + " taskset -c 1").exit_code, 0);
    EXPECT_TRUE(fs::exists(out));
  }
  const ToolResult chosen = run_tool("info", dir_, "POCL_AFFINITY=0");
  EXPECT_NE(chosen.out.find("as the environment says (POCL_AFFINITY=0)"), std::string::npos)
      << chosen.out;
}

// Read before main, before any OpenCL call of this process.
const bool pocl_affinity_unset_at_start = std::getenv("POCL_AFFINITY") == nullptr &&
                                          std::getenv("POCL_MAX_PTHREAD_COUNT") == nullptr &&
                                          std::getenv("POCL_PTHREAD_MIN_THREADS") == nullptr;

TEST(PoclPinning, IsAskedForBeforeOpenClStartsWhereSafe) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  ASSERT_EQ(sched_getaffinity(0, sizeof allowed, &allowed), 0);
  if (!pocl_affinity_unset_at_start ||
      !pocl_pinning_is_safe(sysconf(_SC_NPROCESSORS_ONLN), allowed)) {
    GTEST_SKIP() << "POCL_AFFINITY or a thread count set, or CPUs held back";
  }
  (void)all_opencl_devices();
  const char* affinity = std::getenv("POCL_AFFINITY");
  ASSERT_NE(affinity, nullptr);
  EXPECT_STREQ(affinity, "1");
}

}  // namespace
}  // namespace phongcl::testing
