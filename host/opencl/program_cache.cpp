#include "program_cache.hpp"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <phongcl/context.hpp>
#include <phongcl/testing/measure.hpp>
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

// Programs kept at most: build options depend on the scene (an integer shininess is one),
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
  try {
    program = cl::Program(context_locked(device), std::string(source));
    program.build(std::vector<cl::Device>{device}, options.c_str());
  } catch (const cl::BuildError& error) {
    std::string log;
    for (const auto& [unused_device, device_log] : error.getBuildLog()) log += device_log;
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

std::size_t program_build_count() { return builds.load(); }

}  // namespace phongcl
