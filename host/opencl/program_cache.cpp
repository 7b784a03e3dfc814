#include "program_cache.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <phongcl/context.hpp>
#include <phongcl/detail/measure.hpp>
#include <tuple>

namespace phongcl {
namespace {

// Sources are the library's embedded kernels, so their address names them: no hash of a
// 30 KB text on every shade.
struct ProgramKey {
  cl_device_id device;
  const char* source;
  std::string options;
  bool operator<(const ProgramKey& other) const {
    return std::tie(device, source, options) < std::tie(other.device, other.source, other.options);
  }
};

// Programs kept at most: build options depend on the scene (a chained shininess is one),
// so a long-running process that sees many scenes would otherwise keep every build. The
// least recently used goes first; a shade in flight holds its own reference.
constexpr std::size_t kMaxPrograms = 64;

std::mutex cache_mutex;
// Both guarded by cache_mutex, and never destroyed: released from static destructors at
// exit, OpenCL objects can outlive the implementation's own state (Oclgrind corrupts its
// heap then); the operating system reclaims them with the process.
auto& contexts = *new std::map<cl_device_id, cl::Context>;
struct CachedProgram {
  cl::Program program;
  std::uint64_t last_use = 0;
};
auto& programs = *new std::map<ProgramKey, CachedProgram>;
std::uint64_t uses = 0;
std::atomic<std::size_t> builds{0};

cl::Context context_locked(const cl::Device& device) {
  auto found = contexts.find(device());
  if (found != contexts.end()) return found->second;
  cl::Context context(device);
  contexts.emplace(device(), context);
  return context;
}

// The kernel compiler may write to the process's stderr itself (PoCL's clang prints
// "137 warnings generated." on a cold cache), which is not the user's terminal's business:
// while a program is built, file descriptor 2 goes to a temporary file instead.
// A compiler that ends the process (LLVM's "LLVM ERROR: IO failure on output stream" on a
// full disk calls exit) must not take its last words with it: at exit, an active capture
// puts stderr back and copies what it caught there.
class StderrCapture {
 public:
  StderrCapture() {
    std::fflush(stderr);
    file_ = std::tmpfile();
    if (file_ == nullptr) return;
    saved_ = ::dup(2);
    if (saved_ >= 0 && ::dup2(::fileno(file_), 2) < 0) {
      ::close(saved_);
      saved_ = -1;
    }
    static const bool registered = std::atexit([] {
                                     if (active != nullptr) {
                                       const std::string text = active->finish();
                                       if (::write(2, text.data(), text.size()) < 0) return;
                                     }
                                   }) == 0;
    if (registered) active = this;  // builds are serialized by cache_mutex
  }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;
  ~StderrCapture() { finish(); }

  // Puts stderr back; returns what was written to it meanwhile.
  std::string finish() {
    if (active == this) active = nullptr;
    std::string text;
    if (saved_ >= 0) {
      std::fflush(stderr);
      ::dup2(saved_, 2);
      ::close(saved_);
      saved_ = -1;
      std::rewind(file_);
      char buffer[4096];
      for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, file_)) > 0;) {
        text.append(buffer, n);
      }
    }
    if (file_ != nullptr) std::fclose(file_);
    file_ = nullptr;
    return text;
  }

 private:
  static inline StderrCapture* active = nullptr;
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

// Appends what a build wrote to stderr to the kernel build log: PHONGCL_BUILD_LOG, else
// $XDG_CACHE_HOME/phongcl/build.log, else ~/.cache/phongcl/build.log (docs/building.md).
// Where none can be written, the text is dropped: it never reaches the terminal.
void log_compiler_output(const std::string& text, const std::string& options) {
  if (text.empty()) return;
  namespace fs = std::filesystem;
  fs::path log;
  if (const char* path = std::getenv("PHONGCL_BUILD_LOG"); path && *path) {
    log = path;
  } else if (const char* cache = std::getenv("XDG_CACHE_HOME"); cache && *cache) {
    log = fs::path(cache) / "phongcl" / "build.log";
  } else if (const char* home = std::getenv("HOME"); home && *home) {
    log = fs::path(home) / ".cache" / "phongcl" / "build.log";
  } else {
    return;
  }
  std::error_code ignored;
  if (log.has_parent_path()) fs::create_directories(log.parent_path(), ignored);
  std::ofstream(log, std::ios::app) << "phongcl: kernel build with options '" << options << "':\n"
                                    << text << (text.back() == '\n' ? "" : "\n");
}

}  // namespace

cl::Context shared_context(const cl::Device& device) {
  std::lock_guard<std::mutex> lock(cache_mutex);
  try {
    return context_locked(device);
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "creating an OpenCL context");
  }
}

cl::Program cached_program(const cl::Device& device, const char* source,
                           const std::string& options) {
  // Held during the build too: two threads asking for one program build it once.
  std::lock_guard<std::mutex> lock(cache_mutex);
  ProgramKey key{device(), source, options};
  auto found = programs.find(key);
  if (found != programs.end()) {
    found->second.last_use = ++uses;
    return found->second.program;
  }

  cl::Program program;
  StderrCapture compiler_output;
  try {
    program = cl::Program(context_locked(device), std::string(source));
    program.build(std::vector<cl::Device>{device}, options.c_str());
    log_compiler_output(compiler_output.finish(), options);
  } catch (const cl::BuildError& error) {
    const std::string printed = compiler_output.finish();
    log_compiler_output(printed, options);
    std::string log;
    for (const auto& [unused_device, device_log] : error.getBuildLog()) log += device_log;
    if (log.empty()) log = printed;
    throw Error("building the OpenCL program with options '" + options + "' failed with " +
                    opencl_error_name(error.err()) + "; build log:\n" + log,
                error.err(), log);
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "building the OpenCL program");
  }
  ++builds;
  if (programs.size() >= kMaxPrograms) {
    auto oldest = std::min_element(
        programs.begin(), programs.end(),
        [](const auto& a, const auto& b) { return a.second.last_use < b.second.last_use; });
    programs.erase(oldest);
  }
  programs.emplace(key, CachedProgram{program, ++uses});
  return program;
}

void clear_program_cache() {
  std::lock_guard<std::mutex> lock(cache_mutex);
  programs.clear();
}

std::size_t detail::program_build_count() { return builds.load(); }

}  // namespace phongcl
