// Soak (docs/hardening.md): 1,000 shades in one Context leave resident memory, open file descriptors,
// threads and live OpenCL objects where they were after a warm-up.
#include <dirent.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <string>

#include "devices.hpp"        // private: the cl::Device behind a Context
#include "program_cache.hpp"  // private: the shared cl::Context of that device
#include "test_helpers.hpp"

namespace phongcl::testing {
namespace {

std::size_t resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t size_pages = 0, resident_pages = 0;
  statm >> size_pages >> resident_pages;
  return resident_pages * std::size_t(::sysconf(_SC_PAGESIZE));
}

std::size_t open_descriptors() {
  std::size_t count = 0;
  if (DIR* dir = ::opendir("/proc/self/fd")) {
    while (::readdir(dir) != nullptr) ++count;
    ::closedir(dir);
  }
  return count;
}

std::size_t thread_count() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("Threads:", 0) == 0) return std::stoul(line.substr(8));
  }
  return 0;
}

// Every buffer, queue, program and kernel retains its OpenCL context, so the context's
// reference count is the number of live OpenCL objects on it (plus the cache's own).
cl_uint live_opencl_objects(const Context& context) {
  const cl::Device device = all_opencl_devices().at(std::size_t(context.device().index));
  return phongcl::shared_context(device).getInfo<CL_CONTEXT_REFERENCE_COUNT>();
}

struct Usage {
  std::size_t resident, descriptors, threads;
  cl_uint opencl_objects;
};

Usage usage(const Context& context) {
  return {resident_bytes(), open_descriptors(), thread_count(), live_opencl_objects(context)};
}

TEST(Soak, ThousandShadesInOneContextDoNotGrow) {
  Context context;
  const SceneAndGBuffer input = make_demo(48, 24);
  ShadeOptions options;
  int shade = 0;
  // All six kernel variants in turn, so that every program is built during the warm-up.
  auto next_shade = [&] {
    options.mode = kAllModes[shade % 3];
    options.aov = (shade / 3) % 2 == 1;
    const Image image = context.shade(input.gbuffer, input.scene, options);
    ASSERT_EQ(image.pixel_count(), input.gbuffer.pixel_count());
    ++shade;
  };
  for (int i = 0; i < 50; ++i) next_shade();
  const Usage before = usage(context);
  for (int i = 0; i < 1000; ++i) next_shade();
  const Usage after = usage(context);

  EXPECT_EQ(shade, 1050);
#ifndef __SANITIZE_ADDRESS__  // ASan keeps freed memory resident (its quarantine, 256 MiB)
  EXPECT_LT(after.resident, before.resident + (std::size_t(8) << 20))
      << "resident memory grew from " << before.resident << " to " << after.resident << " bytes";
#endif
  EXPECT_EQ(after.descriptors, before.descriptors);
  // PoCL may start a worker of its own late; a thread per shade would be hundreds.
  EXPECT_LE(after.threads, before.threads + 2);
  EXPECT_EQ(after.opencl_objects, before.opencl_objects);
}

TEST(Soak, LiveOpenCLObjectsAreCounted) {
  // The measure above can fail: a buffer kept alive shows up in it.
  Context context;
  const cl_uint before = live_opencl_objects(context);
  const cl::Device device = all_opencl_devices().at(std::size_t(context.device().index));
  cl::Buffer kept(phongcl::shared_context(device), CL_MEM_READ_WRITE, 64);
  EXPECT_EQ(live_opencl_objects(context), before + 1);
}

}  // namespace
}  // namespace phongcl::testing
