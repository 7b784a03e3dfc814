// Google Benchmark sweep: every variant (phongcl reference, precise, fast and the two
// plain C++ baselines) over resolutions, light counts and shininess, on the same
// synthetic inputs. Each row reports manual time (kernel time for phongcl), and the
// counters pixel_lights_per_second, max_rel_error (against reference on the same input),
// gflops and peak_share (of the measured FMA peak). Rows whose single run would take
// longer than the row cap are not registered; the cap, the calibrated rates and the
// skipped rows are in the output's context.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "fma_peak.hpp"
#include "progress.hpp"
#include "variants.hpp"

namespace {

using phongcl::bench::Variant;

constexpr int sizes[] = {128, 512, 2048};
constexpr int light_counts[] = {1, 16, 64, 256, 4096};
constexpr float shininess_values[] = {24.5f, 32.0f};
// A row is skipped when one run of it (or the reference run it is measured against)
// would take longer than this, from a rate calibrated at startup.
constexpr double row_cap_seconds = 2;
constexpr double reference_cap_seconds = 6;
// Timed runs per row: enough for about this much time, within [2, 30].
constexpr double row_target_seconds = 0.25;

phongcl::bench::Runner& runner() {
  static phongcl::bench::Runner instance;
  return instance;
}

struct InputKey {
  int size, lights;
  float shininess;
  bool operator==(const InputKey& other) const {
    return size == other.size && lights == other.lights && shininess == other.shininess;
  }
};

// The most recent input and its reference image: rows are registered input by input, so
// each reference is computed once without holding every 2048x2048 input in memory.
struct CachedInput {
  InputKey key{0, 0, 0};
  phongcl::SceneAndGBuffer input;
  phongcl::Image reference;
};

const CachedInput& cached_input(const InputKey& key) {
  static CachedInput cache;
  if (!(cache.key == key)) {
    cache.input = phongcl::bench::make_input(key.size, key.lights, key.shininess);
    runner().time(Variant::reference, cache.input, 1, cache.reference);
    cache.key = key;
  }
  return cache;
}

double fma_peak_gflops = 0;

void shade_row(benchmark::State& state, Variant variant, InputKey key) {
  const CachedInput& cached = cached_input(key);
  phongcl::Image output;
  runner().time(variant, cached.input, 1, output);  // warm-up, and the image to measure
  double total_seconds = 0;
  for (auto _ : state) {
    const double seconds = runner().time(variant, cached.input, 1, output, false).front();
    state.SetIterationTime(seconds);
    total_seconds += seconds;
  }
  // Rates from the manual time (Counter::kIsRate would divide by CPU time).
  const double pixel_lights = double(cached.input.gbuffer.pixel_count()) * key.lights;
  const double rate = pixel_lights * double(state.iterations()) / total_seconds;
  const double gflops = rate * phongcl::bench::flops_per_pixel_light * 1e-9;
  state.counters["pixel_lights_per_second"] = rate;
  state.counters["max_rel_error"] = phongcl::compare_images(output, cached.reference).max_relative;
  state.counters["gflops"] = gflops;
  state.counters["peak_share"] = gflops / fma_peak_gflops;
}

// Pixel·lights per second of each variant on a mid-sized input, to size the sweep.
std::map<Variant, double> calibrate_rates() {
  const phongcl::SceneAndGBuffer input = phongcl::bench::make_input(256, 64, 24.5f);
  const double pixel_lights = double(input.gbuffer.pixel_count()) * 64;
  std::map<Variant, double> rates;
  for (Variant variant : phongcl::bench::all_variants()) {
    phongcl::Image output;
    rates[variant] =
        pixel_lights / phongcl::bench::median(runner().time(variant, input, 3, output));
  }
  return rates;
}

// Google Benchmark's filter rule (an extended regex searched in the name; a leading '-'
// negates it), to count the rows the progress bar waits for.
bool matches_filter(const std::string& name, const std::string& filter) {
  if (filter.empty() || filter == "all") return true;
  const bool negated = filter[0] == '-';
  const std::regex pattern(negated ? filter.substr(1) : filter, std::regex::extended);
  return std::regex_search(name, pattern) != negated;
}

// The console table on stdout, and the progress bar after each row.
class ProgressReporter : public benchmark::ConsoleReporter {
 public:
  explicit ProgressReporter(std::size_t total) : progress_(total) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    std::fflush(stdout);
    progress_.step();
  }

 private:
  phongcl::bench::ProgressBar progress_;
};

std::string format(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  phongcl::bench::run_with_passive_openmp_waits(argv);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;

  fma_peak_gflops = phongcl::bench::measure_fma_peak().gflops;
  const std::map<Variant, double> rates = calibrate_rates();
  benchmark::AddCustomContext("phongcl_device", runner().device().name);
  benchmark::AddCustomContext("fma_peak_gflops", format(fma_peak_gflops));
  benchmark::AddCustomContext("flops_per_pixel_light",
                              format(phongcl::bench::flops_per_pixel_light));
  benchmark::AddCustomContext("row_cap_seconds", format(row_cap_seconds));
  benchmark::AddCustomContext("reference_cap_seconds", format(reference_cap_seconds));
  for (const auto& [variant, rate] : rates) {
    benchmark::AddCustomContext("calibrated_rate_" + phongcl::bench::to_string(variant),
                                format(rate));
  }

  const std::string filter = benchmark::GetBenchmarkFilter();
  std::size_t rows = 0;
  std::string skipped;
  for (int size : sizes) {
    for (int lights : light_counts) {
      for (float shininess : shininess_values) {
        const double pixel_lights = double(size) * size * lights;
        const bool reference_fits =
            pixel_lights / rates.at(Variant::reference) <= reference_cap_seconds;
        for (Variant variant : phongcl::bench::all_variants()) {
          const std::string name = phongcl::bench::to_string(variant) + "/" + std::to_string(size) +
                                   "x" + std::to_string(size) +
                                   "/lights:" + std::to_string(lights) +
                                   "/shininess:" + format(shininess);
          const double estimate = pixel_lights / rates.at(variant);
          if (!reference_fits || estimate > row_cap_seconds) {
            skipped += (skipped.empty() ? "" : " ") + name;
            continue;
          }
          const int iterations = std::clamp(int(row_target_seconds / estimate), 2, 30);
          benchmark::RegisterBenchmark(name.c_str(), shade_row, variant,
                                       InputKey{size, lights, shininess})
              ->UseManualTime()
              ->Iterations(iterations)
              ->Unit(benchmark::kMillisecond);
          if (matches_filter(name, filter)) rows += 1;
        }
      }
    }
  }
  benchmark::AddCustomContext("skipped_rows", skipped.empty() ? "none" : skipped);

  ProgressReporter reporter(rows);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
