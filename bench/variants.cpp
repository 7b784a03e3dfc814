#include "variants.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <phongcl/detail/measure.hpp>

#include "baselines.hpp"

namespace phongcl::bench {

void run_with_passive_openmp_waits(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  setenv("OMP_WAIT_POLICY", "passive", 1);
  execv("/proc/self/exe", argv);
}

const std::vector<Variant>& all_variants() {
  static const std::vector<Variant> variants = {
      Variant::reference,
      Variant::precise,
      Variant::fast,
      Variant::baseline_scalar,
      Variant::baseline_openmp_literal,
      Variant::baseline_openmp_simd,
#ifdef PHONGCL_HAVE_HALIDE
      Variant::halide_pow,
      Variant::halide_fast_pow,
#endif
  };
  return variants;
}

bool is_phongcl(Variant variant) {
  return variant == Variant::reference || variant == Variant::precise || variant == Variant::fast;
}

// Seconds of `repeat` runs of `run`, after one untimed run if `warm_up`.
template <typename Run>
std::vector<double> time_calls(int repeat, bool warm_up, Run&& run) {
  if (warm_up) run();
  std::vector<double> seconds;
  for (int i = 0; i < repeat; ++i) {
    const auto start = std::chrono::steady_clock::now();
    run();
    seconds.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return seconds;
}

std::string to_string(Variant variant) {
  switch (variant) {
    case Variant::reference:
      return "reference";
    case Variant::precise:
      return "precise";
    case Variant::fast:
      return "fast";
    case Variant::baseline_scalar:
      return "baseline_scalar";
    case Variant::baseline_openmp_literal:
      return "baseline_openmp_literal";
    case Variant::baseline_openmp_simd:
      return "baseline_openmp_simd";
    case Variant::halide_pow:
      return "halide_pow";
    case Variant::halide_fast_pow:
      return "halide_fast_pow";
  }
  return "unknown";
}

SceneAndGBuffer make_input(int size, int lights, float shininess, int materials) {
  SyntheticOptions options;
  options.width = size;
  options.height = size;
  options.light_count = lights;
  options.shininess = shininess;
  SceneAndGBuffer input = make_synthetic(options);
  if (materials <= 1) return input;
  // Bands of 2 world units along x, each with its own colours and shininess: most vectors
  // of pixels share one material, those across a band's edge do not.
  const Material base = input.scene.materials.front();
  const float shininess_of[] = {shininess, 32.0f, 8.0f, 100.0f};
  input.scene.materials.clear();
  for (int m = 0; m < materials; ++m) {
    Material material = base;
    material.name = "band " + std::to_string(m);
    for (int c = 0; c < 3; ++c) {
      material.diffuse[c] = base.diffuse[(c + m) % 3];
      material.specular[c] = base.specular[c] * (1.0f - 0.15f * float(m % 4));
    }
    material.shininess = shininess_of[m % 4];
    input.scene.materials.push_back(material);
  }
  GBuffer& g = input.gbuffer;
  g.material.assign(g.pixel_count(), 0);
  for (std::size_t i = 0; i < g.pixel_count(); ++i) {
    const float x = g.position_x[i];
    if (std::isfinite(x)) {
      const int band = int(std::floor(x / 2));
      g.material[i] = ((band % materials) + materials) % materials;
    }
  }
  return input;
}

Runner::Runner() {
#ifdef PHONGCL_HAVE_HALIDE
  for (std::size_t s = 0; s < halide_schedules().size(); ++s) {
    halide_pow_.emplace_back(false, int(s));
    halide_fast_pow_.emplace_back(true, int(s));
  }
#endif
}

std::vector<double> Runner::time(Variant variant, const SceneAndGBuffer& input, int repeat,
                                 Image& output, bool warm_up, Timing timing, int halide_schedule) {
  const GBuffer& gbuffer = input.gbuffer;
  const Scene& scene = input.scene;
  if (variant == Variant::halide_pow || variant == Variant::halide_fast_pow) {
#ifdef PHONGCL_HAVE_HALIDE
    HalideShader& halide = (variant == Variant::halide_pow ? halide_pow_ : halide_fast_pow_)
                               .at(std::size_t(halide_schedule));
    if (timing == Timing::whole_into) {
      return time_calls(repeat, warm_up, [&] { halide.shade(gbuffer, scene, output); });
    }
    return time_calls(repeat, warm_up, [&] { output = halide.shade(gbuffer, scene); });
#else
    throw Error("this benchmark was built without Halide");
#endif
  }
  if (!is_phongcl(variant)) {
    const auto shade = variant == Variant::baseline_scalar           ? shade_baseline_scalar
                       : variant == Variant::baseline_openmp_literal ? shade_baseline_openmp_literal
                                                                     : shade_baseline_openmp_simd;
    if (output.width != gbuffer.width || output.height != gbuffer.height ||
        output.channels.size() != 3) {
      output = make_rgb_image(gbuffer.width, gbuffer.height);
    }
    return time_calls(repeat, warm_up, [&] { shade(gbuffer, scene, output); });
  }
  ShadeOptions options;
  options.mode = variant == Variant::reference ? Mode::reference
                 : variant == Variant::precise ? Mode::precise
                                               : Mode::fast;
  if (timing == Timing::whole) {
    return time_calls(repeat, warm_up, [&] { output = context_.shade(gbuffer, scene, options); });
  }
  if (timing == Timing::whole_into) {
    return time_calls(repeat, warm_up, [&] { context_.shade(gbuffer, scene, options, output); });
  }
  std::vector<double> seconds =
      detail::time_kernel(context_, gbuffer, scene, options, repeat + (warm_up ? 1 : 0), &output);
  if (warm_up) seconds.erase(seconds.begin());
  return seconds;
}

}  // namespace phongcl::bench
