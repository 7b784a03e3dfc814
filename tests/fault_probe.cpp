// Test helper (tests/test_faults.cpp): one library call in a process of its own, so that a
// test can run it on a full disk or under a memory limit and see how it ends, exit(1) from
// inside a library included.
//   phongcl_fault_probe save PATH WIDTH HEIGHT   save_image of incompressible noise
//   phongcl_fault_probe load_gbuffer PATH [MIB]  load_gbuffer (with MIB: in an address
//                                                space only MIB MiB larger than the probe's)
//   phongcl_fault_probe load_image PATH          load_image
// Prints "ok" and exits 0, or prints the phongcl::Error's message and exits 3.
#include <sys/resource.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <phongcl/error.hpp>
#include <phongcl/io.hpp>
#include <string>

namespace {

// Limits the address space to its present size plus `mib` MiB: the next large allocation
// fails (std::bad_alloc), as on a machine out of memory.
bool limit_address_space(long mib) {
  long pages = 0;
  std::ifstream("/proc/self/statm") >> pages;
  if (pages <= 0) return false;
  const rlim_t bytes = rlim_t(pages) * rlim_t(::sysconf(_SC_PAGESIZE)) + (rlim_t(mib) << 20);
  const struct rlimit limit = {bytes, bytes};
  return ::setrlimit(RLIMIT_AS, &limit) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return 2;
  const std::string command = argv[1], path = argv[2];
  try {
    if (command == "save" && argc == 5) {
      phongcl::Image image;
      image.width = std::atoi(argv[3]);
      image.height = std::atoi(argv[4]);
      image.channels = {"R", "G", "B"};
      image.planes.resize(3 * image.pixel_count());
      std::uint32_t state = 1;
      for (float& value : image.planes) {
        value = float((state = state * 1664525u + 1013904223u) >> 8) / 16777216.0f;
      }
      phongcl::save_image(image, path);
    } else if (command == "load_gbuffer") {
      if (argc == 4 && !limit_address_space(std::atol(argv[3]))) return 2;
      phongcl::load_gbuffer(path);
    } else if (command == "load_image") {
      phongcl::load_image(path);
    } else {
      return 2;
    }
  } catch (const phongcl::Error& e) {
    std::printf("%s\n", e.what());
    return 3;
  }
  std::printf("ok\n");
  return 0;
}
