// The table of the work phongcl skips (docs/skipping.md), each
// row timed against its own comparison in the same run:
//  - the same scene with and without specular (ks = 0 evaluates no lobe), precise;
//  - 4,096 ranged lights over a 50 x 50 floor: tiled culling against the plain C++
//    OpenMP loop evaluating every pixel-light pair;
//  - the ranged scene with tolerance skips, their speed-up and actual error;
//  - 4,096 spot lights hanging low over the same floor: culling by cone against brute force.
// Errors are against mode reference (which culls exactly too) and, for the ranged scene,
// against the brute-force baseline, which culls nothing: a wrongly culled light would
// show there.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <phongcl/detail/measure.hpp>

#include "baselines.hpp"
#include "json_table.hpp"
#include "variants.hpp"

namespace {

struct Timing {
  double kernel = 0;      // median kernel time
  double end_to_end = 0;  // median whole Context::shade: culling, upload, kernel, read back
  phongcl::ShadeStats stats;
  phongcl::Image image;
};

// Each input's median whole shade (no statistics: they wait for each stage), the inputs
// taken in turns, one shade of each per round, after one warm-up each.
std::vector<double> whole_shades(phongcl::Context& context,
                                 const std::vector<const phongcl::SceneAndGBuffer*>& inputs,
                                 const std::vector<phongcl::ShadeOptions>& options, int repeat) {
  std::vector<std::vector<double>> seconds(inputs.size());
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    context.shade(inputs[i]->gbuffer, inputs[i]->scene, options[i]);
  }
  for (int round = 0; round < repeat; ++round) {
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      const auto start = std::chrono::steady_clock::now();
      const phongcl::Image image = context.shade(inputs[i]->gbuffer, inputs[i]->scene, options[i]);
      seconds[i].push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
  }
  std::vector<double> medians;
  for (const std::vector<double>& s : seconds) medians.push_back(phongcl::bench::median(s));
  return medians;
}

phongcl::ShadeOptions shade_options(phongcl::Mode mode, double tolerance, bool zero_copy) {
  phongcl::ShadeOptions options;
  options.mode = mode;
  options.tolerance = tolerance;
  options.zero_copy = zero_copy;
  return options;
}

// Kernel time (median of `repeat`), statistics and image of one input; end_to_end is filled
// in by whole_shades.
Timing time_phongcl(phongcl::Context& context, const phongcl::SceneAndGBuffer& input,
                    phongcl::Mode mode, double tolerance, int repeat, bool zero_copy = true) {
  Timing timing;
  phongcl::ShadeOptions options = shade_options(mode, tolerance, zero_copy);
  options.collect_stats = true;  // the pairs and the cull time, from one shade of its own
  timing.stats = context.shade(input.gbuffer, input.scene, options, timing.image);
  std::vector<double> seconds = phongcl::detail::time_kernel(context, input.gbuffer, input.scene,
                                                             options, repeat + 1, &timing.image);
  seconds.erase(seconds.begin());  // the first run builds the program
  timing.kernel = phongcl::bench::median(seconds);
  return timing;
}

// time_phongcl for several inputs, their whole shades interleaved.
std::vector<Timing> time_together(phongcl::Context& context,
                                  const std::vector<const phongcl::SceneAndGBuffer*>& inputs,
                                  phongcl::Mode mode, double tolerance, int repeat,
                                  const std::vector<bool>& zero_copy) {
  std::vector<Timing> timings;
  std::vector<phongcl::ShadeOptions> options;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    timings.push_back(time_phongcl(context, *inputs[i], mode, tolerance, repeat, zero_copy[i]));
    options.push_back(shade_options(mode, tolerance, zero_copy[i]));
  }
  const std::vector<double> whole = whole_shades(context, inputs, options, repeat);
  for (std::size_t i = 0; i < inputs.size(); ++i) timings[i].end_to_end = whole[i];
  return timings;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"phongcl_skips: the speed-up and error of the work phongcl skips"};
  int size = 512, ranged_lights = 4096, spot_lights = 4096, repeat = 5;
  std::string out = "bench/results/skips.json";
  app.add_option("--size", size, "width and height of the synthetic G-buffers")
      ->check(CLI::PositiveNumber);
  app.add_option("--ranged-lights", ranged_lights, "lights of the ranged scene")
      ->check(CLI::PositiveNumber);
  app.add_option("--spot-lights", spot_lights, "lights of the spot scene")
      ->check(CLI::PositiveNumber);
  app.add_option("--repeat", repeat, "timed kernel runs (median)")->check(CLI::PositiveNumber);
  app.add_option("--out", out, "JSON output file");
  CLI11_PARSE(app, argc, argv);

  try {
    phongcl::bench::prepare_json_table(out);
    phongcl::Context context;
    nlohmann::json rows = nlohmann::json::array();
    auto add_row = [&](const std::string& name, const Timing& t, double compared_seconds,
                       const std::string& compared_to, double error, double error_brute) {
      const double speedup = compared_seconds / t.end_to_end;
      std::printf("%-44s %9.4f %9.4f %9.4f %11.4g  %-26s %9.3g %9.3g %12llu/%llu\n", name.c_str(),
                  t.kernel, t.stats.seconds_cull, t.end_to_end, speedup, compared_to.c_str(), error,
                  error_brute, static_cast<unsigned long long>(t.stats.pairs_evaluated),
                  static_cast<unsigned long long>(t.stats.pairs_total));
      rows.push_back({{"row", name},
                      {"seconds_kernel", t.kernel},
                      {"seconds_cull", t.stats.seconds_cull},
                      {"seconds_end_to_end", t.end_to_end},
                      {"speedup", speedup},
                      {"compared_to", compared_to},
                      {"max_rel_error_vs_reference", error},
                      {"max_rel_error_vs_brute_force", error_brute},
                      {"pairs_evaluated", t.stats.pairs_evaluated},
                      {"pairs_total", t.stats.pairs_total}});
    };
    std::printf("%-44s %9s %9s %9s %11s  %-26s %9s %9s %s\n", "row", "kernel s", "cull s",
                "total s", "speed-up", "against", "err ref", "err brute", "pairs evaluated");

    // Specular against none, precise, on the benchmark's scene.
    const phongcl::SceneAndGBuffer lit = phongcl::bench::make_input(size, 64, 24.5f);
    phongcl::SceneAndGBuffer matte = lit;
    for (phongcl::Material& m : matte.scene.materials) m.specular = {0, 0, 0};
    const std::vector<Timing> lit_and_matte =
        time_together(context, {&lit, &matte}, phongcl::Mode::precise, 0, repeat, {true, true});
    const Timing& with_specular = lit_and_matte[0];
    const Timing& without = lit_and_matte[1];
    const phongcl::Image matte_reference =
        context.shade(matte.gbuffer, matte.scene, phongcl::Mode::reference);
    const phongcl::Image lit_reference =
        context.shade(lit.gbuffer, lit.scene, phongcl::Mode::reference);
    add_row("64 lights, with specular, precise", with_specular, with_specular.end_to_end, "itself",
            phongcl::compare_images(with_specular.image, lit_reference).max_relative, 0);
    add_row("64 lights, ks = 0, precise", without, with_specular.end_to_end,
            "the same with specular",
            phongcl::compare_images(without.image, matte_reference).max_relative, 0);
    std::printf("%-44s %9.2f (kernel time against kernel time)\n", "  ks = 0 speed-up, kernel only",
                with_specular.kernel / without.kernel);

    // Zero-copy (the kernel reads and writes host memory) against copied buffers, whole shade.
    const phongcl::SceneAndGBuffer* inputs[] = {&lit, &matte};
    for (const phongcl::SceneAndGBuffer* input : inputs) {
      const std::string name = input == &lit ? "64 lights, with specular" : "64 lights, ks = 0";
      const phongcl::Image& reference = input == &lit ? lit_reference : matte_reference;
      const std::vector<Timing> both =
          time_together(context, {input, input}, phongcl::Mode::precise, 0, repeat, {false, true});
      const Timing& copies = both[0];
      const Timing& zero_copy = both[1];
      add_row(name + ", precise, copied buffers", copies, copies.end_to_end, "itself",
              phongcl::compare_images(copies.image, reference).max_relative, 0);
      add_row(name + ", precise, zero-copy", zero_copy, copies.end_to_end, "copied buffers",
              phongcl::compare_images(zero_copy.image, reference).max_relative, 0);
    }

    // Ranged lights: culling against brute force.
    phongcl::SyntheticOptions ranged_options;
    ranged_options.width = ranged_options.height = size;
    ranged_options.light_count = ranged_lights;
    ranged_options.floor_size = 50;
    ranged_options.light_range = 3;
    const phongcl::SceneAndGBuffer ranged = phongcl::make_synthetic(ranged_options);
    // Brute force like every row: a warm-up, then the median of `repeat` runs.
    phongcl::Image brute;
    const double brute_seconds = phongcl::bench::median(phongcl::bench::Runner().time(
        phongcl::bench::Variant::baseline_openmp_simd, ranged, repeat, brute, /*warm_up=*/true));
    std::printf("%-44s %9s %9s %9.4f\n", "brute force (baseline_openmp_simd, median)", "", "",
                brute_seconds);
    const phongcl::Image ranged_reference =
        context.shade(ranged.gbuffer, ranged.scene, phongcl::Mode::reference);
    for (double tolerance : {0.0, 1e-4, 1e-3, 1e-2}) {
      Timing t = time_phongcl(context, ranged, phongcl::Mode::precise, tolerance, repeat);
      t.end_to_end = whole_shades(
          context, {&ranged}, {shade_options(phongcl::Mode::precise, tolerance, true)}, repeat)[0];
      char name[96];
      std::snprintf(name, sizeof name, "%d ranged lights, precise, tolerance %g", ranged_lights,
                    tolerance);
      add_row(name, t, brute_seconds, "brute force",
              phongcl::compare_images(t.image, ranged_reference).max_relative,
              phongcl::compare_images(t.image, brute).max_relative);
    }
    // Spot lights: cones culled per tile against brute force (which evaluates every pair).
    phongcl::SyntheticOptions spot_options = ranged_options;
    spot_options.light_count = spot_lights;
    spot_options.light_range = 0;
    spot_options.light_type = phongcl::LightType::spot;
    const phongcl::SceneAndGBuffer spots = phongcl::make_synthetic(spot_options);
    phongcl::Image spot_brute;
    const double spot_brute_seconds = phongcl::bench::median(phongcl::bench::Runner().time(
        phongcl::bench::Variant::baseline_openmp_simd, spots, repeat, spot_brute, true));
    std::printf("%-44s %9s %9s %9.4f\n", "brute force, spot scene", "", "", spot_brute_seconds);
    const phongcl::Image spot_reference =
        context.shade(spots.gbuffer, spots.scene, phongcl::Mode::reference);
    for (phongcl::Mode mode : {phongcl::Mode::precise, phongcl::Mode::fast}) {
      Timing t = time_phongcl(context, spots, mode, 0, repeat);
      t.end_to_end = whole_shades(context, {&spots}, {shade_options(mode, 0, true)}, repeat)[0];
      char name[96];
      std::snprintf(name, sizeof name, "%d spot lights, %s", spot_lights, phongcl::to_string(mode));
      add_row(name, t, spot_brute_seconds, "brute force",
              phongcl::compare_images(t.image, spot_reference).max_relative,
              phongcl::compare_images(t.image, spot_brute).max_relative);
    }
    phongcl::bench::write_json_table(
        out, nlohmann::json{{"size", size}, {"device", context.device().name}, {"rows", rows}});
  } catch (const std::exception& error) {
    std::cerr << "phongcl_skips: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
