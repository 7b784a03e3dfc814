// The docs/api.md snippet, as a user would write it. Run in a directory holding
// scene.json and gbuffer.exr; writes out.exr.
#include <cstdio>
#include <phongcl/phongcl.hpp>

int main() {
  try {
    phongcl::Context ctx;  // default device
    phongcl::Scene scene = phongcl::load_scene("scene.json");
    phongcl::GBuffer gbuf = phongcl::load_gbuffer("gbuffer.exr", scene);  // its colour passes
    phongcl::Image img = ctx.shade(gbuf, scene);                          // Mode::precise
    phongcl::save_image(img, "out.exr");
  } catch (const phongcl::Error& error) {
    std::fprintf(stderr, "consumer: %s\n", error.what());
    return 1;
  }
  return 0;
}
