// The speed table against the peer: for each case (size, lights, shininess, materials),
// phongcl precise and fast against Halide (Halide::pow and fast_pow) and the OpenMP
// baseline. The headline is the whole call a user pays (for phongcl a Context::shade:
// culling, transfers, kernel, read-back), with phongcl's kernel time as a second column;
// every row carries its max relative error against mode reference. Variants are timed in
// rounds, one run of each per round, after one warm-up each, so that the machine's slow
// and fast moments fall on every variant alike. Prints the table and writes it as JSON.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fma_peak.hpp"
#include "json_table.hpp"
#include "progress.hpp"
#include "variants.hpp"

namespace {

using phongcl::bench::Timing;
using phongcl::bench::Variant;

struct Case {
  std::string name;
  int size;
  int lights;
  float shininess;
  int materials;  // 1, or several with per-pixel indices
  bool with_openmp;
  Timing timing = Timing::whole;  // whole_into: every call into the same image (relighting)
};

const std::vector<Case>& all_cases() {
  static const std::vector<Case> cases = {
      {"512", 512, 64, 24.5f, 1, true},
      {"512-a32", 512, 64, 32.0f, 1, true},
      {"512-materials", 512, 64, 24.5f, 4, true},
      {"512-relight", 512, 64, 24.5f, 1, false, Timing::whole_into},
      {"2048", 2048, 256, 24.5f, 1, false},
      {"128", 128, 16, 24.5f, 1, true},
  };
  return cases;
}

struct Row {
  std::string case_name;
  Variant variant;
  std::vector<double> whole;   // seconds of each round
  std::vector<double> kernel;  // phongcl only
  double max_rel_error = 0;
  int schedule = 0;  // the Halide variants: which of halide_schedules()
};

// The Halide row a variant is held against: pow for precise (and the baselines), fast_pow
// for fast.
Variant peer_of(Variant variant) {
  return variant == Variant::fast ? Variant::halide_fast_pow : Variant::halide_pow;
}

// The goal for a row (whole shade >= 1.5x Halide within the mode's bound), "" where it sets none.
std::string goal(const Case& c, Variant variant, double ratio, double error) {
  if (c.name == "128" || (variant != Variant::precise && variant != Variant::fast)) return "";
  const double bound = variant == Variant::precise ? 1e-5 : 1e-3;
  const char* verdict = ratio >= 2 ? "met (aim 2x)" : ratio >= 1.5 ? "met" : "NOT met";
  return std::string(">= 1.5x within ") + (variant == Variant::precise ? "1e-5" : "1e-3") + ": " +
         (error <= bound ? verdict : "NOT met (error)");
}

}  // namespace

int main(int argc, char** argv) {
  phongcl::bench::run_with_passive_openmp_waits(argv);
  CLI::App app{"phongcl_ratios: whole-shade time of phongcl against Halide on the same inputs"};
  int repeat = 7;
  std::vector<std::string> case_names;
  int size = 0, lights = 0;
  std::string out = "bench/results/ratios.json";
  app.add_option("--cases", case_names,
                 "cases to run (default all): 512, 512-a32, 512-materials, 512-relight, 2048, "
                 "128")
      ->delimiter(',');
  app.add_option("--size", size, "instead of the cases: one case of this width and height")
      ->check(CLI::PositiveNumber);
  app.add_option("--lights", lights, "lights of the --size case (default 64)")
      ->check(CLI::PositiveNumber);
  app.add_option("--repeat", repeat, "rounds (the median is reported)")->check(CLI::PositiveNumber);
  app.add_option("--out", out, "JSON output file");
  CLI11_PARSE(app, argc, argv);

  std::vector<Case> cases;
  if (size > 0) {
    cases.push_back({std::to_string(size), size, lights > 0 ? lights : 64, 24.5f, 1, true});
  } else {
    for (const Case& c : all_cases()) {
      if (case_names.empty() ||
          std::find(case_names.begin(), case_names.end(), c.name) != case_names.end()) {
        cases.push_back(c);
      }
    }
    if (cases.empty()) {
      std::cerr << "phongcl_ratios: no such case\n";
      return 1;
    }
  }

  try {
    phongcl::bench::prepare_json_table(out);
#ifdef PHONGCL_HAVE_HALIDE
    const std::vector<std::string> halide_schedule_names = phongcl::bench::halide_schedules();
#else
    const std::vector<std::string> halide_schedule_names;
#endif
    phongcl::bench::Runner runner;
    const phongcl::bench::FmaPeak peak = phongcl::bench::measure_fma_peak();
    std::vector<Row> rows;
    phongcl::bench::ProgressBar progress(cases.size());
    for (const Case& c : cases) {
      const phongcl::SceneAndGBuffer input =
          phongcl::bench::make_input(c.size, c.lights, c.shininess, c.materials);
      // Every Halide variant once per schedule: the peer is the fastest of them.
      std::vector<std::pair<Variant, int>> variants = {{Variant::precise, 0}, {Variant::fast, 0}};
      if (c.with_openmp) variants.push_back({Variant::baseline_openmp_simd, 0});
      for (Variant v : phongcl::bench::all_variants()) {
        if (v != Variant::halide_pow && v != Variant::halide_fast_pow) continue;
        for (std::size_t s = 0; s < halide_schedule_names.size(); ++s)
          variants.push_back({v, int(s)});
      }
      phongcl::Image reference;
      std::vector<phongcl::Image> scratch(variants.size());  // reused by whole_into
      runner.time(Variant::reference, input, 1, reference, /*warm_up=*/false);
      const std::size_t first = rows.size();
      for (const auto& [v, schedule] : variants) {
        Row row{c.name, v, {}, {}, 0, schedule};
        phongcl::Image output;
        runner.time(v, input, 1, output, /*warm_up=*/false, c.timing, schedule);  // warm-up
        row.max_rel_error = phongcl::compare_images(output, reference).max_relative;
        rows.push_back(row);
      }
      for (int round = 0; round < repeat; ++round) {
        for (std::size_t r = first; r < rows.size(); ++r) {
          Row& row = rows[r];
          phongcl::Image& output = scratch[r - first];
          row.whole.push_back(
              runner.time(row.variant, input, 1, output, false, c.timing, row.schedule).front());
          if (phongcl::bench::is_phongcl(row.variant)) {
            phongcl::Image kernel_output;
            row.kernel.push_back(
                runner.time(row.variant, input, 1, kernel_output, false, Timing::kernel).front());
          }
        }
      }
      progress.step();
    }

    const phongcl::DeviceSettings settings = runner.settings();
    std::printf(
        "median of %d rounds, device %s (ISA class %s; %s), FMA peak %.1f GFLOP/s "
        "(kernels/fma_peak.cl)\n",
        repeat, runner.device().name.c_str(), phongcl::to_string(settings.isa).c_str(),
        settings.source.c_str(), peak.gflops);
    std::printf(
        "whole: one whole call (phongcl: Context::shade); kernel: phongcl's kernel alone; "
        "x peer: Halide whole / this whole\n(pow for precise and the baseline, fast_pow "
        "for fast; the fastest of the Halide schedules, named); %% peak: nominal %.0f flops per "
        "pixel·light over the whole call\n",
        phongcl::bench::flops_per_pixel_light);
    std::printf("%-14s %-30s %9s %19s %9s %7s %11s %6s  %s\n", "case", "variant", "whole s",
                "(min - max)", "kernel s", "x peer", "max rel err", "% peak", "goal");
    nlohmann::json json_rows = nlohmann::json::array();
    for (const Row& row : rows) {
      const Case& c = *std::find_if(cases.begin(), cases.end(),
                                    [&](const Case& k) { return k.name == row.case_name; });
      const double whole = phongcl::bench::median(row.whole);
      const double kernel = row.kernel.empty() ? 0 : phongcl::bench::median(row.kernel);
      double peer = 0;
      std::string peer_schedule;
      for (const Row& other : rows) {
        if (other.case_name != row.case_name || other.variant != peer_of(row.variant)) continue;
        const double other_whole = phongcl::bench::median(other.whole);
        if (peer == 0 || other_whole < peer) {
          peer = other_whole;
          peer_schedule = halide_schedule_names[std::size_t(other.schedule)];
        }
      }
      const double ratio = peer > 0 ? peer / whole : 0;
      const double pixel_lights = double(c.size) * c.size * c.lights;
      const double peak_share =
          pixel_lights * phongcl::bench::flops_per_pixel_light / whole * 1e-9 / peak.gflops;
      const bool is_halide =
          row.variant == Variant::halide_pow || row.variant == Variant::halide_fast_pow;
      const std::string name = phongcl::bench::to_string(row.variant) +
                               (is_halide ? "/" + halide_schedule_names[std::size_t(row.schedule)]
                                : peer_schedule.empty() ? ""
                                                        : " (vs " + peer_schedule + ")");
      const std::string row_goal = goal(c, row.variant, ratio, row.max_rel_error);
      const std::string kernel_text = row.kernel.empty() ? "-" : std::to_string(kernel);
      std::printf(
          "%-14s %-30s %9.5f (%8.5f - %8.5f) %9s %7.2f %11.3g %6.1f  %s\n", row.case_name.c_str(),
          name.c_str(), whole, *std::min_element(row.whole.begin(), row.whole.end()),
          *std::max_element(row.whole.begin(), row.whole.end()), kernel_text.substr(0, 8).c_str(),
          ratio, row.max_rel_error, 100 * peak_share, row_goal.c_str());
      json_rows.push_back(
          {{"case", row.case_name},
           {"width", c.size},
           {"height", c.size},
           {"lights", c.lights},
           {"shininess", c.shininess},
           {"materials", c.materials},
           {"variant", phongcl::bench::to_string(row.variant)},
           {"schedule", is_halide ? halide_schedule_names[std::size_t(row.schedule)] : ""},
           {"peer_schedule", peer_schedule},
           {"seconds_shade_median", whole},
           {"seconds_shade", row.whole},
           {"seconds_kernel_median", kernel},
           {"seconds_kernel", row.kernel},
           {"ratio_to_halide", ratio},
           {"max_rel_error", row.max_rel_error},
           {"nominal_peak_share", peak_share},
           {"issue_goal", row_goal}});
    }
    const nlohmann::json json = {{"repeat", repeat},
                                 {"device", runner.device().name},
                                 {"isa_class", phongcl::to_string(settings.isa)},
                                 {"kernel_settings", settings.source},
                                 {"fma_peak_gflops", peak.gflops},
                                 {"flops_per_pixel_light", phongcl::bench::flops_per_pixel_light},
                                 {"rows", json_rows}};
    phongcl::bench::write_json_table(out, json);
  } catch (const std::exception& error) {
    std::cerr << "phongcl_ratios: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
