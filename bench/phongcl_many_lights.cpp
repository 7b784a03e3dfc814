// Scale in lights: ranged lights of equal density over a floor seen from above
// (make_light_field), 4,096 / 65,536 / 1,000,000 of them at 2048x2048, so that a pixel
// meets about as many lights in every row. Per row: the whole shade (median), the host's
// culling, the pixel-light pairs evaluated, the kernel time per evaluated pair, and the max
// relative error of precise on a few thousand sampled pixels against a double-precision
// brute force over every light (tests/reference_model.hpp: the C++ double model).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <phongcl/phongcl.hpp>
#include <phongcl/testing/measure.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "json_table.hpp"
#include "reference_model.hpp"

namespace {

// Max relative error (docs/model.md's measure, its floor taken over the samples) of
// `image` at `samples` random pixels with geometry, against the double model evaluated
// over every light of the scene.
double sampled_error(const phongcl::SceneAndGBuffer& input, const phongcl::Image& image,
                     int samples) {
  const phongcl::GBuffer& g = input.gbuffer;
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, g.pixel_count() - 1);
  std::vector<std::size_t> pixels;
  while (int(pixels.size()) < samples) {
    const std::size_t i = pick(rng);
    if (std::isfinite(g.position_x[i])) pixels.push_back(i);
  }
  std::vector<std::array<double, 3>> truth(pixels.size());
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> workers;
  for (unsigned t = 0; t < threads; ++t) {
    workers.emplace_back([&, t] {
      for (std::size_t k = t; k < pixels.size(); k += threads) {
        const std::size_t i = pixels[k];
        const phongcl::Vec3 p{g.position_x[i], g.position_y[i], g.position_z[i]};
        const phongcl::Vec3 n{g.normal_x[i], g.normal_y[i], g.normal_z[i]};
        truth[k] =
            phongcl::testing::reference_pixel(p, n, input.scene.materials[0], input.scene).total();
      }
    });
  }
  for (std::thread& worker : workers) worker.join();
  double largest = 0;
  for (const auto& rgb : truth) largest = std::max({largest, rgb[0], rgb[1], rgb[2]});
  double worst = 0;
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    for (std::size_t c = 0; c < 3; ++c) {
      const double ref = truth[k][c];
      const double out = image.plane(c)[pixels[k]];
      worst = std::max(worst, std::fabs(out - ref) / std::max(std::fabs(ref), 1e-6 * largest));
    }
  }
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"phongcl_many_lights: shading time and culling against the number of lights"};
  std::vector<int> light_counts = {4096, 65536, 1000000};
  int size = 2048, repeat = 3, samples = 2000;
  std::string out = "bench/results/many_lights.json";
  app.add_option("--lights", light_counts, "the rows' light counts")->delimiter(',');
  app.add_option("--size", size, "width and height")->check(CLI::PositiveNumber);
  app.add_option("--repeat", repeat, "whole shades per row (median)")->check(CLI::PositiveNumber);
  app.add_option("--samples", samples, "pixels checked against the double brute force")
      ->check(CLI::PositiveNumber);
  app.add_option("--out", out, "JSON output file");
  CLI11_PARSE(app, argc, argv);
  try {
    phongcl::bench::prepare_json_table(out);
    phongcl::Context context;
    nlohmann::json rows = nlohmann::json::array();
    std::printf("%dx%d, precise, ranged lights of 25 per unit area, device %s\n", size, size,
                context.device().name.c_str());
    std::printf("%10s %8s %10s %9s %9s %8s %14s %12s %10s\n", "lights", "floor", "whole s",
                "kernel s", "cull s", "tile", "pairs", "ns/pair", "max error");
    for (int lights : light_counts) {
      phongcl::LightFieldOptions options;
      options.width = options.height = size;
      options.light_count = lights;
      const phongcl::SceneAndGBuffer input = phongcl::make_light_field(options);
      phongcl::ShadeOptions with_stats;
      with_stats.collect_stats = true;
      phongcl::Image image;
      const phongcl::ShadeStats stats =
          context.shade(input.gbuffer, input.scene, with_stats, image);
      std::vector<double> whole;
      for (int r = 0; r < repeat; ++r) {
        const auto start = std::chrono::steady_clock::now();
        const phongcl::Image again = context.shade(input.gbuffer, input.scene);
        whole.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      }
      const double error = sampled_error(input, image, samples);
      const double per_pair =
          stats.seconds_kernel / double(std::max<std::uint64_t>(1, stats.pairs_evaluated));
      const double floor = std::sqrt(double(lights) / options.density);
      const std::string tile =
          std::to_string(stats.tile_size) + "x" + std::to_string(stats.tile_rows);
      std::printf("%10d %8.1f %10.3f %9.3f %9.3f %8s %14llu %12.3f %10.2g\n", lights, floor,
                  phongcl::median(whole), stats.seconds_kernel, stats.seconds_cull, tile.c_str(),
                  static_cast<unsigned long long>(stats.pairs_evaluated), per_pair * 1e9, error);
      rows.push_back({{"lights", lights},
                      {"floor_side", floor},
                      {"seconds_shade_median", phongcl::median(whole)},
                      {"seconds_kernel", stats.seconds_kernel},
                      {"seconds_cull", stats.seconds_cull},
                      {"tile_size", stats.tile_size},
                      {"tile_rows", stats.tile_rows},
                      {"pairs_evaluated", stats.pairs_evaluated},
                      {"pairs_total", stats.pairs_total},
                      {"ns_per_evaluated_pair", per_pair * 1e9},
                      {"max_rel_error_sampled", error},
                      {"samples", samples}});
    }
    phongcl::bench::write_json_table(
        out, nlohmann::json{{"size", size}, {"device", context.device().name}, {"rows", rows}});
  } catch (const std::exception& error) {
    std::cerr << "phongcl_many_lights: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
