// Faults lose nothing (docs/hardening.md, "Faults"): a full disk is an error, never a
// success or the end of the process; a signal leaves no temporary file, and a run after a
// SIGKILL removes those the killed run left; no output is ever an input.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

namespace fs = std::filesystem;

// How a test fills a disk. `tmpfs`: the output directory is a tmpfs of a few KiB, mounted
// in a mount namespace of the command's own (util-linux unshare), so that it never shows
// on the machine; where that cannot be made (not root, a chroot, a container without the
// right) it falls back to the other. `shim`: tests/full_disk_shim.cpp, preloaded, fails
// the writes to files in the directory past that many bytes with ENOSPC, as a full disk
// does (it needs no rights, and leaves PoCL's own files alone).
enum class FullDisk { tmpfs, shim };

bool can_mount_tmpfs() {
  static const bool can =
      ::geteuid() == 0 && std::system(
                              "unshare --mount --propagation private sh -c "
                              "'mount -t tmpfs -o size=4k phongcl-probe /mnt' 2>/dev/null") == 0;
  return can;
}

// `script` (a shell script's path), run by sh with `dir` full after `bytes` (rounded up to
// whole pages for tmpfs; `dir` is then empty when the script starts).
std::string on_full_disk(FullDisk kind, const fs::path& dir, std::size_t bytes,
                         const std::string& script) {
  if (kind == FullDisk::tmpfs && can_mount_tmpfs()) {
    return "unshare --mount --propagation private sh -c 'mount -t tmpfs -o size=" +
           std::to_string((bytes + 4095) / 4096 * 4) + "k phongcl-full " + dir.string() +
           " && sh " + script + "'";
  }
  // Under ASan (scripts/sanitize.sh) a preloaded library must be allowed to come first.
  return "ASAN_OPTIONS=$ASAN_OPTIONS:verify_asan_link_order=0 PHONGCL_SHIM_FULL_DIR=" +
         fs::canonical(dir).string() + " PHONGCL_SHIM_FULL_BYTES=" + std::to_string(bytes) +
         " LD_PRELOAD=" + PHONGCL_FULL_DISK_SHIM + " sh " + script;
}

std::string kind_name(const ::testing::TestParamInfo<FullDisk>& param_info) {
  return param_info.param == FullDisk::tmpfs ? "tmpfs" : "shim";
}

class Faults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fresh_temp_dir(
        "faults_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    full_ = dir_ / "full";
    capture_ = dir_ / "capture";
    fs::create_directories(full_);
    fs::create_directories(capture_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Runs `command` (stdout and stderr to capture/) on a full `full_`, then lists what is
  // left there, seen from inside (a tmpfs goes with its namespace). Returns the exit code.
  int run_on_full_disk(FullDisk kind, std::size_t bytes, const std::string& command) {
    const std::string cap = capture_.string();
    std::ofstream(capture_ / "run.sh")
        << command << " >" << cap << "/out.txt 2>" << cap << "/err.txt\necho $? >" << cap
        << "/rc.txt\nls -A " << full_.string() << " >" << cap << "/left.txt\n";
    std::system(on_full_disk(kind, full_, bytes, (capture_ / "run.sh").string()).c_str());
    out_ = file_bytes(capture_ / "out.txt");
    err_ = file_bytes(capture_ / "err.txt");
    left_ = file_bytes(capture_ / "left.txt");
    const std::string rc = file_bytes(capture_ / "rc.txt");
    return rc.empty() ? -1 : std::stoi(rc);
  }

  fs::path dir_, full_, capture_;
  std::string out_, err_, left_;
};

class FullDiskTest : public Faults, public ::testing::WithParamInterface<FullDisk> {};

// save_image on a full disk: the probe prints the Error and exits 3; it must not exit 1
// from inside libjpeg, and nothing may be left, under the final name or a temporary one.
TEST_P(FullDiskTest, SaveImageOfEachFormatIsAnErrorAndLeavesNothing) {
  for (const char* name : {"o.png", "o.jpg", "o.exr"}) {
    const std::string out = (full_ / name).string();
    const int rc = run_on_full_disk(GetParam(), 64 << 10,
                                    std::string(PHONGCL_FAULT_PROBE) + " save " + out + " 512 512");
    EXPECT_EQ(rc, 3) << name << ": " << out_ << err_;
    EXPECT_NE(out_.find(out + ": cannot write"), std::string::npos) << out_ << err_;
    EXPECT_EQ(left_, "") << name;
  }
}

// The tool on a full disk: exit code 1 and one line naming the file, never "wrote".
TEST_P(FullDiskTest, RenderToAFullDiskFailsInOneLine) {
  const SceneAndGBuffer demo = make_demo(512, 256);
  save_gbuffer(demo.gbuffer, path("g.exr"));
  save_scene(demo.scene, path("s.json"));
  const std::string render =
      "render --gbuffer " + path("g.exr") + " --scene " + path("s.json") + " --out ";
  for (const char* name : {"o.png", "o.jpg"}) {
    // First where there is room, then with room for half of that.
    const ToolResult fits = run_tool(render + path(name), capture_);
    ASSERT_EQ(fits.exit_code, 0) << fits.err;
    const std::size_t size = fs::file_size(path(name));
    const std::string out = (full_ / name).string();
    const int rc = run_on_full_disk(GetParam(), std::max<std::size_t>(4096, size / 2),
                                    std::string(PHONGCL_TOOL_PATH) + " " + render + out);
    EXPECT_EQ(rc, 1) << name << ": " << out_ << err_;
    EXPECT_EQ(out_.find("wrote"), std::string::npos) << out_;
    EXPECT_EQ(std::count(err_.begin(), err_.end(), '\n'), 1) << err_;
    EXPECT_EQ(err_.rfind("phongcl: " + out + ": cannot write", 0), 0u) << err_;
    EXPECT_EQ(left_, "") << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, FullDiskTest, ::testing::Values(FullDisk::tmpfs, FullDisk::shim),
                         kind_name);

// A frame sequence of `frames` frames of one 512 x 512 G-buffer: in.exr, s.json.
void write_sequence_inputs(const fs::path& dir) {
  const SceneAndGBuffer demo = make_demo(512, 512);
  save_gbuffer(demo.gbuffer, (dir / "g.exr").string());
  save_scene(demo.scene, (dir / "s.json").string());
}

std::vector<std::string> temporaries_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".tmp-") != std::string::npos) names.push_back(name);
  }
  return names;
}

// A signal, and whether a thread that blocks no signal runs from before main (as libraries
// start them: tests/early_thread_shim.cpp), so that the signal may reach a thread the
// program did not start.
struct SignalCase {
  int signal;
  bool early_thread;
};

class Signals : public Faults, public ::testing::WithParamInterface<SignalCase> {};

// A signal while a frame is being written: the tool ends by that signal (exit status
// 128 + n in a shell) and leaves no temporary; the frames it finished are whole.
TEST_P(Signals, EndTheRenderWithoutTemporaries) {
  write_sequence_inputs(dir_);
  const std::string out = (full_ / "o_%04d.exr").string();
  // Everything the child needs, made before the fork (a child of a threaded process may
  // only make async-signal-safe calls).
  const std::string err_path = (capture_ / "err.txt").string(), gbuffer = path("g.exr"),
                    scene = path("s.json");
  const char* const args[] = {PHONGCL_TOOL_PATH, "render", "--gbuffer", gbuffer.c_str(), "--scene",
                              scene.c_str(),     "--out",  out.c_str(), "--frames",      "1-40",
                              "--compression",   "none",   nullptr};
  std::vector<std::string> environment;
  const bool early = GetParam().early_thread;
  for (char** variable = environ; *variable != nullptr; ++variable) {
    const std::string entry = *variable;
    if (!early || (entry.rfind("LD_PRELOAD=", 0) != 0 && entry.rfind("ASAN_OPTIONS=", 0) != 0))
      environment.push_back(entry);
  }
  if (early) {
    const char* preload = std::getenv("LD_PRELOAD");
    environment.push_back(std::string("LD_PRELOAD=") + PHONGCL_EARLY_THREAD_SHIM +
                          (preload ? std::string(":") + preload : ""));
    // Under ASan (scripts/sanitize.sh) a preloaded library must be allowed to come first.
    const char* asan = std::getenv("ASAN_OPTIONS");
    environment.push_back(std::string("ASAN_OPTIONS=") + (asan ? std::string(asan) + ":" : "") +
                          "verify_asan_link_order=0");
  }
  std::vector<char*> envp;
  for (std::string& entry : environment) envp.push_back(entry.data());
  envp.push_back(nullptr);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int null = ::open("/dev/null", O_WRONLY);
    if (err < 0 || null < 0 || ::dup2(err, 2) < 0 || ::dup2(null, 1) < 0) std::_Exit(126);
    // Not ignored, as a shell's background job ignores SIGINT: the tool would keep it so.
    for (const int signal : {SIGINT, SIGTERM, SIGHUP}) ::signal(signal, SIG_DFL);
    ::execve(PHONGCL_TOOL_PATH, const_cast<char* const*>(args), envp.data());
    std::_Exit(127);
  }
  // The signal goes as soon as a temporary is there (polled every 0.2 ms).
  bool seen = false;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!seen && std::chrono::steady_clock::now() < give_up) {
    if (::waitpid(child, nullptr, WNOHANG) != 0) break;
    seen = !temporaries_in(full_).empty();
    if (!seen) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ::kill(child, GetParam().signal);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(seen) << "no temporary file was ever seen: " << file_bytes(capture_ / "err.txt");
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << status;
  EXPECT_EQ(WTERMSIG(status), GetParam().signal);
  EXPECT_EQ(temporaries_in(full_), std::vector<std::string>{});
  const Image reference = shared_context().shade(load_gbuffer(path("g.exr")),
                                                 load_scene(path("s.json")), Mode::precise);
  for (const auto& entry : fs::directory_iterator(full_)) {
    const Image frame = load_image(entry.path().string());
    EXPECT_EQ(frame.planes, reference.planes) << entry.path();
  }
}

std::string signal_name(const ::testing::TestParamInfo<SignalCase>& param_info) {
  return std::string(sigabbrev_np(param_info.param.signal)) +
         (param_info.param.early_thread ? "_early_thread" : "");
}

INSTANTIATE_TEST_SUITE_P(Faults, Signals,
                         ::testing::Values(SignalCase{SIGINT, false}, SignalCase{SIGTERM, false},
                                           SignalCase{SIGHUP, false}, SignalCase{SIGINT, true},
                                           SignalCase{SIGTERM, true}, SignalCase{SIGHUP, true}),
                         signal_name);

// The pid of a process that has ended (and been reaped).
pid_t gone_process() {
  const pid_t child = ::fork();
  if (child == 0) std::_Exit(0);
  ::waitpid(child, nullptr, 0);
  return child;
}

// A run removes the temporaries of its outputs that a process which is gone left (a
// SIGKILL cannot be caught), and nothing else: not those of a live process, not those of
// other names, not files that only look alike.
TEST_F(Faults, ARunRemovesTheStaleTemporariesOfItsOutputsOnly) {
  write_sequence_inputs(dir_);
  const std::string dead = std::to_string(gone_process());
  const std::string alive = std::to_string(::getppid());
  const std::vector<std::string> stale = {"o_0001.tmp-" + dead + "-0.exr",
                                          "o_0002.tmp-" + dead + "-17.exr"};
  const std::vector<std::string> kept = {
      "o_0001.tmp-" + alive + "-3.exr",  // a process that is still there
      "other.tmp-" + dead + "-0.exr",    // not an output of this run
      "o_0001.tmp-" + dead + "-x.exr",   // not phongcl's naming
      "o_0001.tmp-" + dead + "-0.png",   // another extension: another output
      "notes.txt"};
  for (const std::string& name : stale) std::ofstream(full_ / name) << "partial";
  for (const std::string& name : kept) std::ofstream(full_ / name) << "kept";
  const ToolResult result =
      run_tool("render --gbuffer " + path("g.exr") + " --scene " + path("s.json") + " --out " +
                   (full_ / "o_%04d.exr").string() + " --frames 1-2",
               capture_);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  for (const std::string& name : stale) EXPECT_FALSE(fs::exists(full_ / name)) << name;
  for (const std::string& name : kept) EXPECT_EQ(file_bytes(full_ / name), "kept") << name;
  EXPECT_TRUE(fs::exists(full_ / "o_0001.exr"));
}

// remove_temporaries itself: a temporary another process holds locked is in use, whatever
// its name says (a writer in another process namespace, or on another machine).
TEST_F(Faults, ALockedTemporaryIsInUse) {
  const std::string dead = std::to_string(gone_process());
  const fs::path temp = full_ / ("o.tmp-" + dead + "-0.exr");
  std::ofstream(temp) << "partial";
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t holder = ::fork();
  if (holder == 0) {  // locks it as a writer does, then waits to be killed
    const int fd = ::open(temp.c_str(), O_RDONLY);
    ::flock(fd, LOCK_EX);
    if (::write(ready[1], "x", 1) == 1) ::pause();
    std::_Exit(0);
  }
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  EXPECT_EQ(remove_temporaries({(full_ / "o.exr").string()}), 0u);
  EXPECT_TRUE(fs::exists(temp));
  ::kill(holder, SIGKILL);
  ::waitpid(holder, nullptr, 0);
  EXPECT_EQ(remove_temporaries({(full_ / "o.exr").string()}), 1u);
  EXPECT_FALSE(fs::exists(temp));
  ::close(ready[0]);
  ::close(ready[1]);
}

// A 5 KB G-buffer whose header says 20000 x 4000 pixels (a file cut short after its first
// block of lines): the readers may allocate no more than what its bytes could hold, not
// the 2.2 GB of planes the header asks for. Peak memory of a process of its own.
TEST_F(Faults, ATruncatedFileWithAHugeHeaderAllocatesLittle) {
  save_gbuffer(GBuffer(16, 16), path("small.exr"));
  std::string bytes = file_bytes(path("small.exr"));
  for (const char* window : {"dataWindow", "displayWindow"}) {  // box2i: x0 y0 x1 y1
    const std::size_t at = bytes.find(std::string(window) + '\0' + "box2i" + '\0');
    ASSERT_NE(at, std::string::npos) << window;
    const std::size_t box = at + std::strlen(window) + 7 + 4;
    const int32_t corner[2] = {19999, 3999};
    std::memcpy(&bytes[box + 8], corner, sizeof corner);
  }
  bytes.resize(5000, '\0');
  std::ofstream(path("huge.exr"), std::ios::binary) << bytes;
  for (const char* call : {"load_gbuffer", "load_image"}) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      const int null = ::open("/dev/null", O_WRONLY);
      if (null < 0 || ::dup2(null, 1) < 0) std::_Exit(126);
      ::execl(PHONGCL_FAULT_PROBE, PHONGCL_FAULT_PROBE, call, path("huge.exr").c_str(),
              static_cast<char*>(nullptr));
      std::_Exit(127);
    }
    int status = 0;
    struct rusage usage {};
    ASSERT_EQ(::wait4(child, &status, 0, &usage), child);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 3) << call << ": status " << status;
    EXPECT_LT(usage.ru_maxrss, 300 << 10) << call << ": peak " << usage.ru_maxrss << " KiB";
  }
  try {
    load_gbuffer(path("huge.exr"));
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path("huge.exr") + ": cannot read pixels"),
              std::string::npos)
        << e.what();
  }
}

// A G-buffer too large for the memory left: an Error naming the file and the bytes its
// pixels asked for (exit 3 from the probe), not std::bad_alloc or the end of the process.
TEST_F(Faults, AGBufferLargerThanTheMemoryLeftIsAnErrorNamingIt) {
#ifdef __SANITIZE_ADDRESS__
  GTEST_SKIP() << "not under AddressSanitizer (its shadow memory needs the address space)";
#endif
  save_gbuffer(GBuffer(2048, 2048), path("big.exr"));  // 7 planes of 16 MiB
  const std::string command = std::string(PHONGCL_FAULT_PROBE) + " load_gbuffer " +
                              path("big.exr") + " 48 >" + path("out.txt");
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 3) << file_bytes(path("out.txt"));
  EXPECT_EQ(file_bytes(path("out.txt"))
                .rfind(path("big.exr") + ": out of memory reading its pixels (", 0),
            0u)
      << file_bytes(path("out.txt"));
  // Without the limit the same file loads.
  ASSERT_EQ(std::system((std::string(PHONGCL_FAULT_PROBE) + " load_gbuffer " + path("big.exr") +
                         " >/dev/null")
                            .c_str()),
            0);
}

}  // namespace
}  // namespace phongcl::testing
