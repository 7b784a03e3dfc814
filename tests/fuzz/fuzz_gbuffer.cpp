// libFuzzer target: load_gbuffer on arbitrary bytes, written to a temporary .exr file (the
// reader takes a path). Any outcome but a GBuffer or a phongcl::Error is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <phongcl/error.hpp>
#include <phongcl/io.hpp>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static const std::string path =
      "/tmp/phongcl_fuzz_gbuffer_" + std::to_string(::getpid()) + ".exr";
  if (std::FILE* file = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, file);
    std::fclose(file);
  } else {
    return 0;
  }
  phongcl::Limits limits;
  limits.max_pixels = 1 << 16;  // a header may claim any size: keep allocations small
  try {
    const phongcl::GBuffer g = phongcl::load_gbuffer(path, limits);
    // What load_gbuffer returns is always whole: every plane width * height long.
    const std::size_t n = g.pixel_count();
    for (const auto* plane :
         {&g.position_x, &g.position_y, &g.position_z, &g.normal_x, &g.normal_y, &g.normal_z}) {
      if (plane->size() != n) __builtin_trap();
    }
    if (!g.material.empty() && g.material.size() != n) __builtin_trap();
    if (!g.planes_match_size()) __builtin_trap();
  } catch (const phongcl::Error&) {
  }
  try {  // with the colour passes Blender writes, so that their lookup is fuzzed too
    const phongcl::GBuffer g = phongcl::load_gbuffer(path, limits, {"DiffCol", "GlossCol"});
    if (!g.planes_match_size() || g.colour_passes.size() != 2) __builtin_trap();
  } catch (const phongcl::Error&) {
  }
  return 0;
}
