// The cost of each light type, of attenuation and of colour passes (docs/model.md), each
// against the point-light scene of the same size: 64 lights over the synthetic floor,
// whole shade (what a user pays per Context::shade) and kernel time, precise and fast,
// each with its max relative error against mode reference. Scenes are timed in rounds,
// one shade of each per round after a warm-up, so the machine's slow moments fall on
// every row alike. Prints the table and writes it as JSON.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <phongcl/detail/measure.hpp>
#include <phongcl/phongcl.hpp>
#include <phongcl/testing/measure.hpp>
#include <string>
#include <vector>

#include "json_table.hpp"

namespace {

struct Row {
  std::string name;
  phongcl::SceneAndGBuffer input;
  phongcl::Mode mode;
  phongcl::Culling culling;
  std::vector<double> whole, kernel;
  double max_rel_error = 0;
};

phongcl::SceneAndGBuffer scene_of(int size, int lights, phongcl::LightType type, bool attenuated,
                                  bool passes) {
  phongcl::SyntheticOptions options;
  options.width = options.height = size;
  options.light_count = lights;
  options.light_type = type;
  if (attenuated) options.attenuation = {1, 0.05f, 0.01f};
  options.colour_passes = passes;
  return phongcl::make_synthetic(options);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "phongcl_light_types: each light type, attenuation and colour passes against "
      "point lights"};
  int size = 512, lights = 64, repeat = 7;
  std::string out = "bench/results/light_types.json";
  app.add_option("--size", size, "width and height")->check(CLI::PositiveNumber);
  app.add_option("--lights", lights, "lights of every scene")->check(CLI::PositiveNumber);
  app.add_option("--repeat", repeat, "rounds (the median is reported)")->check(CLI::PositiveNumber);
  app.add_option("--out", out, "JSON output file");
  CLI11_PARSE(app, argc, argv);

  try {
    phongcl::bench::prepare_json_table(out);
    phongcl::Context context;
    using phongcl::LightType;
    struct Kind {
      const char* name;
      LightType type;
      bool attenuated, passes;
      phongcl::Culling culling = phongcl::Culling::automatic;
    };
    // Spot lights hang low (make_synthetic) and culling drops most of their pairs; the
    // unculled row measures what the cone itself costs in the kernel.
    const Kind kinds[] = {
        {"point", LightType::point, false, false},
        {"point, attenuated", LightType::point, true, false},
        {"directional", LightType::directional, false, false},
        {"spot", LightType::spot, false, false},
        {"spot, not culled", LightType::spot, false, false, phongcl::Culling::never},
        {"spot, attenuated", LightType::spot, true, false},
        {"point, colour passes", LightType::point, false, true}};
    std::vector<Row> rows;
    for (phongcl::Mode mode : {phongcl::Mode::precise, phongcl::Mode::fast}) {
      for (const Kind& kind : kinds) {
        rows.push_back({kind.name,
                        scene_of(size, lights, kind.type, kind.attenuated, kind.passes),
                        mode,
                        kind.culling,
                        {},
                        {},
                        0});
      }
    }
    for (Row& row : rows) {  // warm-up (builds the program) and the error
      const phongcl::Image reference =
          context.shade(row.input.gbuffer, row.input.scene, phongcl::Mode::reference);
      phongcl::ShadeOptions options;
      options.mode = row.mode;
      options.culling = row.culling;
      row.max_rel_error = phongcl::compare_images(
                              context.shade(row.input.gbuffer, row.input.scene, options), reference)
                              .max_relative;
    }
    for (int round = 0; round < repeat; ++round) {
      for (Row& row : rows) {
        phongcl::ShadeOptions options;
        options.mode = row.mode;
        options.culling = row.culling;
        const auto start = std::chrono::steady_clock::now();
        const phongcl::Image image = context.shade(row.input.gbuffer, row.input.scene, options);
        row.whole.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        row.kernel.push_back(
            phongcl::detail::time_kernel(context, row.input.gbuffer, row.input.scene, options, 1)
                .front());
      }
    }
    std::printf("%dx%d, %d lights, median of %d rounds, device %s\n", size, size, lights, repeat,
                context.device().name.c_str());
    std::printf("%-24s %-8s %12s %10s %12s %10s %10s\n", "scene", "mode", "whole ms", "x point",
                "kernel ms", "x point", "max error");
    nlohmann::json table = nlohmann::json::array();
    for (const Row& row : rows) {
      const Row& point = rows[row.mode == phongcl::Mode::precise ? 0 : std::size(kinds)];
      const double whole = phongcl::median(row.whole), kernel = phongcl::median(row.kernel);
      const double point_whole = phongcl::median(point.whole);
      const double point_kernel = phongcl::median(point.kernel);
      std::printf("%-24s %-8s %12.3f %10.2f %12.3f %10.2f %10.2g\n", row.name.c_str(),
                  phongcl::to_string(row.mode), whole * 1e3, whole / point_whole, kernel * 1e3,
                  kernel / point_kernel, row.max_rel_error);
      table.push_back({{"scene", row.name},
                       {"mode", phongcl::to_string(row.mode)},
                       {"seconds_shade_median", whole},
                       {"seconds_kernel_median", kernel},
                       {"shade_over_point", whole / point_whole},
                       {"kernel_over_point", kernel / point_kernel},
                       {"max_rel_error", row.max_rel_error}});
    }
    phongcl::bench::write_json_table(out, nlohmann::json{{"size", size},
                                                         {"lights", lights},
                                                         {"device", context.device().name},
                                                         {"rows", table}});
  } catch (const std::exception& error) {
    std::cerr << "phongcl_light_types: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
