// Test helper (tests/test_faults.cpp): one library call in a process of its own, so that a
// test can run it on a full disk or under a memory limit and see how it ends, exit(1) from
// inside a library included.
//   phongcl_fault_probe save PATH WIDTH HEIGHT   save_image of incompressible noise
//   phongcl_fault_probe load_gbuffer PATH        load_gbuffer
//   phongcl_fault_probe load_image PATH          load_image
// Prints "ok" and exits 0, or prints the phongcl::Error's message and exits 3.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <phongcl/error.hpp>
#include <phongcl/io.hpp>
#include <string>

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
