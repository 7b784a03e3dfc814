// Device problems (docs/hardening.md): no OpenCL platform, a failing kernel build, and a device
// without double precision.
#include <unistd.h>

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

}  // namespace
}  // namespace phongcl::testing
