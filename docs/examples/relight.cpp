// Build a scene in code, relight one G-buffer frame after frame into one image, and
// measure the error of fast mode against the double-precision reference.
#include <cstdio>
#include <phongcl/phongcl.hpp>

int main() {
  // A 64 x 64 floor facing +z at z = 0 (every pixel has geometry, material 0).
  phongcl::GBuffer gbuffer(64, 64);
  for (std::size_t i = 0; i < gbuffer.pixel_count(); ++i) {
    const float x = float(i % 64) / 16 - 2, y = float(i / 64) / 16 - 2;
    gbuffer.set_pixel(i, {x, y, 0}, {0, 0, 1});
  }
  phongcl::Scene scene;
  scene.observer = {0, -3, 4};
  scene.materials = {
      {"plastic", {0.05f, 0.05f, 0.05f}, {0.6f, 0.2f, 0.2f}, {0.4f, 0.4f, 0.4f}, 32}};
  scene.lights = {{{0, 0, 2}, {1, 1, 1}, 0}};

  phongcl::Context context;
  phongcl::ShadeOptions options;
  options.mode = phongcl::Mode::fast;
  options.collect_stats = true;
  phongcl::Image image;  // its memory is reused from the second frame on
  for (int frame = 0; frame < 4; ++frame) {
    scene.lights[0].position = {float(frame) - 1.5f, 0, 2};  // the light moves
    const phongcl::ShadeStats stats = context.shade(gbuffer, scene, options, image);
    const phongcl::Image truth = context.shade(gbuffer, scene, phongcl::Mode::reference);
    const phongcl::ErrorStats error = phongcl::compare_images(image, truth);
    std::printf("frame %d: kernel %.6f s, max relative error %.2g (fast's bound 1e-3)\n", frame,
                stats.seconds_kernel, error.max_relative);
    if (error.max_relative > 1e-3) return 1;
  }
  return 0;
}
