// The phongcl command-line tool (docs/cli.md): demo, render, bench, info.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <phongcl/phongcl.hpp>
#include <phongcl/testing/measure.hpp>
#include <phongcl/testing/stress.hpp>
#include <string>
#include <thread>
#include <vector>

#include "mpi_render.hpp"
#include "report.hpp"
#ifdef PHONGCL_HAVE_HALIDE
#include "halide_baseline.hpp"
#endif
#include "progress_bar.hpp"

namespace phongcl::kernels {
extern const char* const plot_source;  // bench/plot.py, embedded by CMake
}  // namespace phongcl::kernels

namespace {

namespace fs = std::filesystem;
using phongcl::tool::MetBy;
using phongcl::tool::report_error;
using phongcl::tool::report_written;

// Refuses to run when an output (derived ones, such as the heat map, included) is one of the
// inputs of any frame: the same file on disk, through a link or another spelling of its
// path, or for an output not there yet the same normalized path. Inputs are never
// overwritten, and nothing is written before this check.
void check_outputs_are_not_inputs(const std::vector<std::string>& outputs,
                                  const std::vector<std::string>& inputs) {
  std::map<std::pair<dev_t, ino_t>, std::string> input_files;
  std::map<fs::path, std::string> input_paths;
  std::error_code ignored;
  for (const std::string& input : inputs) {
    struct stat file {};
    if (::stat(input.c_str(), &file) == 0)
      input_files.emplace(std::pair(file.st_dev, file.st_ino), input);
    input_paths.emplace(fs::weakly_canonical(input, ignored), input);
  }
  for (const std::string& output : outputs) {
    struct stat file {};
    auto same = input_files.end();
    if (::stat(output.c_str(), &file) == 0) same = input_files.find({file.st_dev, file.st_ino});
    const auto spelled = input_paths.find(fs::weakly_canonical(output, ignored));
    const std::string* input = same != input_files.end()      ? &same->second
                               : spelled != input_paths.end() ? &spelled->second
                                                              : nullptr;
    if (input) {
      throw phongcl::Error(output + ": the output path is also an input (" + *input +
                           "); refusing to overwrite it");
    }
  }
}

// This run's outputs, whose temporaries the signal thread removes.
std::mutex outputs_mutex;
std::vector<std::string> run_outputs;

// Before anything is written: refuses outputs that are inputs, hands the outputs to the
// signal thread, and removes the temporaries of them that runs ended by SIGKILL (or a
// crash) left behind.
void prepare_outputs(const std::vector<std::string>& outputs,
                     const std::vector<std::string>& inputs) {
  check_outputs_are_not_inputs(outputs, inputs);
  std::lock_guard<std::mutex> lock(outputs_mutex);
  run_outputs = outputs;
  phongcl::remove_temporaries(run_outputs);
}

// The signal handler's end of a pipe to the thread that ends the process.
int signal_pipe[2] = {-1, -1};

extern "C" void forward_signal(int signal) {
  const int saved_errno = errno;
  const unsigned char number = static_cast<unsigned char>(signal);
  [[maybe_unused]] const ssize_t written = ::write(signal_pipe[1], &number, 1);
  errno = saved_errno;
}

// SIGINT, SIGTERM and SIGHUP (those not ignored, as nohup ignores SIGHUP) are caught by a
// handler in whichever thread they reach, not blocked and waited for: libraries start
// threads before main that block nothing (OpenBLAS's, where it is the BLAS), and such a
// thread would take the signal and end the process at once. The handler tells one thread,
// which removes this process's temporaries beside the outputs and then ends the process by
// the same signal (exit status 128 + its number, as without it).
void end_on_signals_without_temporaries() {
  if (::pipe2(signal_pipe, O_CLOEXEC) != 0) return;  // then signals end the process as always
  std::thread([] {
    unsigned char number = 0;
    ssize_t got = 0;
    do {
      got = ::read(signal_pipe[0], &number, 1);
    } while (got < 0 && errno == EINTR);
    if (got != 1) return;
    {
      std::lock_guard<std::mutex> lock(outputs_mutex);
      phongcl::remove_temporaries(run_outputs, true);
    }
    std::signal(number, SIG_DFL);
    std::raise(number);
  }).detach();
  for (const int signal : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction action {};
    if (::sigaction(signal, nullptr, &action) != 0 || action.sa_handler == SIG_IGN) continue;
    action = {};
    action.sa_handler = forward_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    ::sigaction(signal, &action, nullptr);
  }
}

// The paths of `pattern` for every frame of `frames`, or `pattern` itself without frames.
std::vector<std::string> frame_paths(const std::string& pattern,
                                     std::optional<std::pair<int, int>> frames) {
  if (!frames) return {pattern};
  std::vector<std::string> paths;
  for (int frame = frames->first; frame <= frames->second; ++frame) {
    paths.push_back(phongcl::frame_path(pattern, frame));
  }
  return paths;
}

// Resource limits on the input files (docs/hardening.md); the defaults are the library's.
void add_limit_options(CLI::App* command, phongcl::Limits& limits) {
  command->add_option("--max-pixels", limits.max_pixels, "refuse larger G-buffers (pixels)");
  command->add_option("--max-width", limits.max_width, "refuse wider G-buffers (pixels)");
  command->add_option("--max-height", limits.max_height, "refuse taller G-buffers (pixels)");
  command->add_option("--max-lights", limits.max_lights, "refuse scenes with more lights");
  command->add_option("--max-materials", limits.max_materials, "refuse more materials");
  command->add_option("--max-scene-bytes", limits.max_scene_bytes, "refuse longer scene files");
}

phongcl::Context open_context(const std::optional<std::string>& device) {
  return device ? phongcl::Context(*device) : phongcl::Context();
}

// --devices LIST (render only) or else the one device of --device / the default.
phongcl::DeviceGroup open_device_group(const std::optional<std::string>& device,
                                       const std::string& device_list) {
  if (device_list.empty()) {
    return device ? phongcl::DeviceGroup({phongcl::device_index(*device)}) : phongcl::DeviceGroup();
  }
  if (device) throw phongcl::Error("give either --device or --devices, not both");
  return phongcl::DeviceGroup(phongcl::parse_device_list(device_list));
}

// `options` asking for the pairs and stage times where `wanted` (--stats, the bench's
// stage rows).
phongcl::ShadeOptions with_stats(phongcl::ShadeOptions options, bool wanted = true) {
  options.collect_stats = wanted;
  return options;
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The stage times of one shade on stderr; load and save where they are >= 0 (a frame of a
// sequence is loaded and saved on other threads, overlapping the shading).
// `save_overlapped`: bands were read, shaded and written side by side; `seconds_save`
// is then the time of all of it, from reading the scene to the file in place.
void print_stats(const phongcl::ShadeStats& stats, double seconds_load, double seconds_save,
                 bool save_overlapped = false) {
  const double share =
      stats.pairs_total > 0 ? 100.0 * double(stats.pairs_evaluated) / double(stats.pairs_total) : 0;
  const std::string tiles = stats.tile_size > 0
                                ? "tiles of " + std::to_string(stats.tile_size) + "x" +
                                      std::to_string(stats.tile_rows) + " pixels"
                                : "not culled (it would not pay)";
  const std::string bands =
      stats.bands > 0 ? ", in " + std::to_string(stats.bands) + " bands of rows" : "";
  std::fprintf(stderr, "pixel-light pairs evaluated: %llu of %llu (%.3g%%), %s%s\n",
               static_cast<unsigned long long>(stats.pairs_evaluated),
               static_cast<unsigned long long>(stats.pairs_total), share, tiles.c_str(),
               bands.c_str());
  std::fprintf(stderr, "time:");
  if (seconds_load >= 0) std::fprintf(stderr, " load %.4f s,", seconds_load);
  std::fprintf(stderr, " cull %.4f s, build %.4f s, upload %.4f s, kernel %.4f s, read back %.4f s",
               stats.seconds_cull, stats.seconds_build, stats.seconds_upload, stats.seconds_kernel,
               stats.seconds_read_back);
  if (seconds_save >= 0) {
    std::fprintf(stderr,
                 save_overlapped ? ", read, shade and save (overlapped) %.4f s" : ", save %.4f s",
                 seconds_save);
  }
  std::fprintf(stderr, "\n");
}

std::string light_count_heat_map_path(const std::string& out) { return out + ".lightcount.png"; }

// Writes <out>.lightcount.png: the "lightcount" channel as a heat map from black (no
// light) through red and yellow to white (the most lights of any tile).
void save_light_count_heat_map(const phongcl::Image& image, const std::string& out) {
  const float* counts = image.plane(image.channel_index("lightcount"));
  const std::size_t n = image.pixel_count();
  const float most = n > 0 ? std::max(1.0f, *std::max_element(counts, counts + n)) : 1.0f;
  phongcl::Image heat;
  heat.width = image.width;
  heat.height = image.height;
  heat.channels = {"R", "G", "B"};
  heat.planes.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const float t = counts[i] / most;
    heat.plane(0)[i] = std::min(1.0f, 3 * t);
    heat.plane(1)[i] = std::clamp(3 * t - 1, 0.0f, 1.0f);
    heat.plane(2)[i] = std::clamp(3 * t - 2, 0.0f, 1.0f);
  }
  const std::string path = light_count_heat_map_path(out);
  phongcl::save_image(heat, path);
  report_written("%s (lights per tile: black 0, red %.0f, yellow %.0f, white %.0f)", path.c_str(),
                 double(most) / 3, 2 * double(most) / 3, double(most));
}

bool has_extension(const std::string& path, const std::string& extension) {
  std::string actual = std::filesystem::path(path).extension().string();
  std::transform(actual.begin(), actual.end(), actual.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return actual == extension;
}

// "512x256" -> {512, 256}
std::pair<int, int> parse_size(const std::string& text) {
  int width = 0, height = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &width, &x, &height, &extra) != 3 || x != 'x' ||
      width <= 0 || height <= 0) {
    throw phongcl::Error("--synthetic '" + text + "': expected WIDTHxHEIGHT, e.g. 512x512");
  }
  return {width, height};
}

struct BenchInput {
  phongcl::GBuffer gbuffer;
  phongcl::Scene scene;
  std::string name;
};

// The Halide peer (bench/halide_baseline.hpp), where this build has it, on inputs it
// shades: point lights without range or attenuation, shininess > 0, no colour passes.
bool halide_suits(const BenchInput& input) {
#ifdef PHONGCL_HAVE_HALIDE
  const phongcl::Scene& scene = input.scene;
  return std::all_of(scene.lights.begin(), scene.lights.end(),
                     [](const phongcl::Light& light) {
                       return light.type == phongcl::LightType::point && light.range == 0 &&
                              !light.has_attenuation();
                     }) &&
         std::all_of(scene.materials.begin(), scene.materials.end(),
                     [](const phongcl::Material& m) { return m.shininess > 0; }) &&
         phongcl::colour_passes_used(scene).empty();
#else
  (void)input;
  return false;
#endif
}

// The Halide peer's schedules (bench/halide_phong_generator.cpp); none without Halide.
std::vector<std::string> halide_schedule_names() {
#ifdef PHONGCL_HAVE_HALIDE
  return phongcl::bench::halide_schedules();
#else
  return {};
#endif
}

// `variant` 0: Halide::pow, 1: fast_pow (as phongcl_ratios' halide_pow, halide_fast_pow),
// with the schedule of that index.
phongcl::Image shade_with_halide(int variant, int schedule, const BenchInput& input) {
#ifdef PHONGCL_HAVE_HALIDE
  phongcl::bench::HalideShader shader(variant == 1, schedule);
  return shader.shade(input.gbuffer, input.scene);
#else
  (void)variant;
  (void)schedule;
  (void)input;
  throw phongcl::Error("this phongcl was built without the Halide peer");
#endif
}

// One row of the bench table: a mode (and tolerance), or the Halide peer, over the rounds.
struct BenchRow {
  std::string name;  // "precise", "fast, tolerance 0.001", "halide_pow"
  phongcl::Mode mode = phongcl::Mode::precise;
  double tolerance = 0;
  int halide = -1;          // >= 0: the Halide peer (0 pow, 1 fast_pow) instead of phongcl
  int halide_schedule = 0;  // which of halide_schedule_names()
  // Seconds per round: a whole shade without statistics (what a program pays), then a
  // shade with statistics for the stages (each waited for on its own).
  std::vector<double> shade, kernel, cull, build, upload, read_back;
  double first_build = 0;     // the first shade's program build (see docs/building.md)
  phongcl::ShadeStats stats;  // the pairs
  phongcl::ErrorStats error;
  double bound = 0;  // the mode's bound plus the tolerance; < 0: none (the Halide peer)
  bool holds() const { return bound < 0 || error.max_relative <= bound; }
};

double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

// Pixels that are not background (types.hpp, GBuffer): the pixels of pairs_total.
std::size_t geometry_pixels(const phongcl::GBuffer& g) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < g.pixel_count(); ++i) {
    const float values[] = {g.position_x[i], g.position_y[i], g.position_z[i],
                            g.normal_x[i],   g.normal_y[i],   g.normal_z[i]};
    const bool finite =
        std::all_of(std::begin(values), std::end(values), [](float v) { return std::isfinite(v); });
    const bool zero_normal = values[3] == 0 && values[4] == 0 && values[5] == 0;
    count += finite && !zero_normal && (g.material.empty() || g.material[i] >= 0) ? 1 : 0;
  }
  return count;
}

struct BenchPlan {
  int repeat = 0;     // > 0: exactly this many rounds; 0: until max_rounds or the budget
  double budget = 5;  // seconds of rounds (at least min_rounds)
  static constexpr int min_rounds = 7, max_rounds = 101;
};

// Measures every row on the same input, warm, in rounds (each round shades every row once,
// in turn, so that a load on the machine falls on all of them alike).
int measure_rows(phongcl::Context& context, const BenchInput& input, std::vector<BenchRow>& rows,
                 const BenchPlan& plan) {
  auto options_of = [](const BenchRow& row) {
    phongcl::ShadeOptions options;
    options.mode = row.mode;
    options.tolerance = row.tolerance;
    return options;
  };
  // Warm-up: builds each program (before the reference's, so that each row's first build
  // is its own) and touches every page.
  std::vector<phongcl::Image> first_images;
  for (BenchRow& row : rows) {
    if (row.halide >= 0) {
      first_images.push_back(shade_with_halide(row.halide, row.halide_schedule, input));
      continue;
    }
    first_images.emplace_back();
    row.stats =
        context.shade(input.gbuffer, input.scene, with_stats(options_of(row)), first_images.back());
    row.first_build = row.stats.seconds_build;
  }
  const phongcl::Image reference =
      context.shade(input.gbuffer, input.scene, phongcl::Mode::reference);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    rows[r].error = phongcl::compare_images(first_images[r], reference);
  }
  const Clock::time_point start = Clock::now();
  int rounds = 0;
  auto more = [&] {
    if (plan.repeat > 0) return rounds < plan.repeat;
    return rounds < BenchPlan::min_rounds ||
           (rounds < BenchPlan::max_rounds && seconds_since(start) < plan.budget);
  };
  phongcl::Image image;
  for (; more(); ++rounds) {
    for (BenchRow& row : rows) {
      const Clock::time_point shade_start = Clock::now();
      if (row.halide >= 0) {
        image = shade_with_halide(row.halide, row.halide_schedule, input);
        row.shade.push_back(seconds_since(shade_start));
        continue;
      }
      context.shade(input.gbuffer, input.scene, options_of(row), image);
      row.shade.push_back(seconds_since(shade_start));
      row.stats = context.shade(input.gbuffer, input.scene, with_stats(options_of(row)), image);
      row.kernel.push_back(row.stats.seconds_kernel);
      row.cull.push_back(row.stats.seconds_cull);
      row.build.push_back(row.stats.seconds_build);
      row.upload.push_back(row.stats.seconds_upload);
      row.read_back.push_back(row.stats.seconds_read_back);
    }
  }
  return rounds;
}

// The rows of a bench call: --mode M alone, else every mode the device has and, for each
// --tolerance, precise and fast with it; the Halide peer where built and the input suits it.
std::vector<BenchRow> bench_rows(const phongcl::DeviceInfo& device, const BenchInput& input,
                                 std::optional<phongcl::Mode> mode,
                                 const std::vector<double>& tolerances) {
  std::vector<BenchRow> rows;
  auto add = [&](phongcl::Mode m, double tolerance) {
    BenchRow row;
    row.mode = m;
    row.tolerance = tolerance;
    row.name = phongcl::to_string(m);
    if (tolerance > 0) {
      char text[64];
      std::snprintf(text, sizeof text, "%s, tolerance %g", row.name.c_str(), tolerance);
      row.name = text;
    }
    row.bound = phongcl::mode_error_bound(m) + tolerance;
    rows.push_back(row);
  };
  if (mode) {
    add(*mode, tolerances.empty() ? 0 : tolerances.front());
    return rows;
  }
  if (device.has_fp64) add(phongcl::Mode::reference, 0);
  std::vector<double> levels = {0};
  for (double tolerance : tolerances) {
    if (tolerance > 0) levels.push_back(tolerance);
  }
  for (double tolerance : levels) {
    for (phongcl::Mode m : {phongcl::Mode::precise, phongcl::Mode::fast}) add(m, tolerance);
  }
  if (halide_suits(input)) {
    const std::vector<std::string> schedules = halide_schedule_names();
    for (int variant : {0, 1}) {
      for (std::size_t schedule = 0; schedule < schedules.size(); ++schedule) {
        BenchRow row;
        row.name =
            std::string(variant == 0 ? "halide_pow/" : "halide_fast_pow/") + schedules[schedule];
        row.halide = variant;
        row.halide_schedule = int(schedule);
        row.bound = -1;
        rows.push_back(row);
      }
    }
  }
  return rows;
}

// A mode's kernel settings (phongcl/tuning.hpp) as bench --json shows them.
nlohmann::json settings_json(const phongcl::KernelSettings& settings,
                             const std::string& source = "") {
  nlohmann::json json = {{"pixels_per_work_item", settings.pixels_per_work_item},
                         {"work_group_size", settings.work_group_size}};
  if (!source.empty()) json["source"] = source;
  return json;
}

nlohmann::json bench_json(const BenchInput& input, const phongcl::Context& context,
                          const std::vector<BenchRow>& rows, int rounds) {
  nlohmann::json json_rows = nlohmann::json::array();
  for (const BenchRow& row : rows) {
    nlohmann::json r = {{"name", row.name},
                        {"mode", row.halide >= 0 ? row.name : phongcl::to_string(row.mode)},
                        {"tolerance", row.tolerance},
                        {"seconds_shade_median", phongcl::median(row.shade)},
                        {"seconds_shade_min", min_of(row.shade)},
                        {"seconds_shade_max", max_of(row.shade)},
                        {"max_rel_error", row.error.max_relative},
                        {"mean_rel_error", row.error.mean_relative},
                        {"max_abs_error", row.error.max_absolute},
                        {"max_ulps", row.error.max_ulps},
                        {"bound", row.bound >= 0 ? nlohmann::json(row.bound) : nlohmann::json()},
                        {"holds", row.holds()}};
    if (row.halide < 0) {
      r["seconds_kernel_median"] = phongcl::median(row.kernel);
      r["seconds_kernel_min"] = min_of(row.kernel);
      r["seconds_cull_median"] = phongcl::median(row.cull);
      r["seconds_build_median"] = phongcl::median(row.build);
      r["seconds_upload_median"] = phongcl::median(row.upload);
      r["seconds_read_back_median"] = phongcl::median(row.read_back);
      r["seconds_first_build"] = row.first_build;
      r["pairs_evaluated"] = row.stats.pairs_evaluated;
      r["pairs_total"] = row.stats.pairs_total;
    }
    json_rows.push_back(r);
  }
  return {{"input", input.name},
          {"device", context.device().name},
          {"width", input.gbuffer.width},
          {"height", input.gbuffer.height},
          {"pixels", input.gbuffer.pixel_count()},
          {"geometry_pixels", geometry_pixels(input.gbuffer)},
          {"lights", input.scene.lights.size()},
          {"rounds", rounds},
          {"isa_class", phongcl::to_string(context.settings().isa)},
          {"kernel_settings",
           {{"precise", settings_json(context.settings().precise)},
            {"fast", settings_json(context.settings().fast)},
            {"source", context.settings().source}}},
          {"rows", json_rows}};
}

// `phongcl bench --mode M --json`: the one object of before (docs/cli.md), its keys'
// meanings unchanged (seconds_median: the kernel's).
nlohmann::json bench_one_mode_json(const BenchInput& input, const phongcl::Context& context,
                                   const BenchRow& row, int rounds) {
  const double kernel_median = phongcl::median(row.kernel);
  const double pixel_lights =
      double(input.gbuffer.pixel_count()) * double(input.scene.lights.size());
  return {{"input", input.name},
          {"device", context.device().name},
          {"pixels", input.gbuffer.pixel_count()},
          {"lights", input.scene.lights.size()},
          {"mode", phongcl::to_string(row.mode)},
          {"tolerance", row.tolerance},
          {"repeat", rounds},
          {"seconds_median", kernel_median},
          {"seconds_min", min_of(row.kernel)},
          {"seconds_shade_median", phongcl::median(row.shade)},
          {"seconds_shade_min", min_of(row.shade)},
          {"seconds_cull", phongcl::median(row.cull)},
          {"pairs_total", row.stats.pairs_total},
          {"pairs_evaluated", row.stats.pairs_evaluated},
          {"pixel_lights_per_second", kernel_median > 0 ? pixel_lights / kernel_median : 0},
          {"max_rel_error", row.error.max_relative},
          {"mean_rel_error", row.error.mean_relative},
          {"max_abs_error", row.error.max_absolute},
          {"max_ulps", row.error.max_ulps},
          {"isa_class", phongcl::to_string(context.settings().isa)},
          {"kernel_settings",
           settings_json(context.settings().of(row.mode), context.settings().source)}};
}

void print_bench_table(const BenchInput& input, const phongcl::Context& context,
                       const std::vector<BenchRow>& rows, int rounds) {
  const std::size_t geometry = geometry_pixels(input.gbuffer);
  std::printf(
      "%s: %d x %d pixels (%zu with geometry) x %zu lights on %s; medians of %d rounds, "
      "each shading every row once\n",
      input.name.c_str(), input.gbuffer.width, input.gbuffer.height, geometry,
      input.scene.lights.size(), context.device().name.c_str(), rounds);
  std::printf("%-26s %9s %21s %9s %8s %8s %8s %8s  %-22s %9s %9s %7s %s\n", "mode", "shade s",
              "(min - max)", "kernel s", "cull s", "build s", "upload s", "read s",
              "pairs evaluated", "max rel", "mean rel", "bound", "holds");
  for (const BenchRow& row : rows) {
    char range[64];
    std::snprintf(range, sizeof range, "(%.6f - %.6f)", min_of(row.shade), max_of(row.shade));
    std::printf("%-26s %9.6f %21s", row.name.c_str(), phongcl::median(row.shade), range);
    if (row.halide >= 0) {
      std::printf(" %9s %8s %8s %8s %8s  %-22s", "-", "-", "-", "-", "-", "-");
    } else {
      char pairs[64];
      std::snprintf(pairs, sizeof pairs, "%llu/%llu (%.3g%%)",
                    static_cast<unsigned long long>(row.stats.pairs_evaluated),
                    static_cast<unsigned long long>(row.stats.pairs_total),
                    row.stats.pairs_total > 0
                        ? 100.0 * double(row.stats.pairs_evaluated) / double(row.stats.pairs_total)
                        : 100.0);
      std::printf(" %9.6f %8.6f %8.6f %8.6f %8.6f  %-22s", phongcl::median(row.kernel),
                  phongcl::median(row.cull), phongcl::median(row.build),
                  phongcl::median(row.upload), phongcl::median(row.read_back), pairs);
    }
    char bound[16] = "-";
    if (row.bound > 0) std::snprintf(bound, sizeof bound, "%.1e", row.bound);
    std::printf(" %9.3g %9.3g %7s %s\n", row.error.max_relative, row.error.mean_relative, bound,
                row.bound > 0 ? (row.holds() ? "yes" : "NO") : "-");
  }
  std::printf(
      "shade: one whole Context::shade, as a program pays it (min - max over the rounds); "
      "kernel and the stages: a second shade per round with statistics, each stage waited "
      "for.\npairs: pixel-light pairs the kernel evaluated after light culling, of those "
      "possible: the %zu pixels with geometry x the lights of non-zero intensity.\n"
      "max rel, mean rel: relative error against reference; bound: the mode's "
      "(docs/model.md) plus the tolerance; holds: max rel <= bound.\n",
      geometry);
  std::printf("first shade (program build, or PoCL's kernel cache; docs/building.md):");
  for (const BenchRow& row : rows) {
    if (row.halide < 0) std::printf(" %s %.3f s", row.name.c_str(), row.first_build);
  }
  std::printf("\n");
}

std::string shell_quoted(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// The python that draws --plot: PHONGCL_PYTHON where set, else the first of python3 in
// PATH and Debian's /usr/bin/python3 that imports matplotlib (a virtual environment's
// python3 may lack it); "" if none.
std::string plot_python() {
  const char* chosen = std::getenv("PHONGCL_PYTHON");
  const std::vector<std::string> candidates =
      chosen != nullptr ? std::vector<std::string>{chosen}
                        : std::vector<std::string>{"python3", "/usr/bin/python3"};
  for (const std::string& python : candidates) {
    const std::string probe = shell_quoted(python) + " -c 'import matplotlib' >/dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) return python;
  }
  return "";
}

// --plot FILE.png is checked before anything is measured: a PNG path that is no input,
// and a python with matplotlib to draw it.
void check_plot_output(const std::string& path, const std::vector<std::string>& inputs) {
  if (!has_extension(path, ".png")) throw phongcl::Error(path + ": --plot writes a .png file");
  check_outputs_are_not_inputs({path}, inputs);
  if (plot_python().empty()) {
    throw phongcl::Error(
        "--plot needs python3 with matplotlib (Debian python3-matplotlib, in "
        "scripts/install-deps.sh --all; or PHONGCL_PYTHON=/path/to/python); nothing was "
        "measured");
  }
}

// Draws the bench table with bench/plot.py (embedded in the tool) into `path`, through a
// file beside it renamed into place: no half-written picture is ever left.
void draw_plot(const nlohmann::json& table, const std::string& path) {
  namespace fs = std::filesystem;
  const std::string partial = path + ".partial.png";
  const std::string data = path + ".partial.json";
  {
    std::ofstream file(data);
    file << table.dump(2) << "\n";
    if (!file) throw phongcl::Error(data + ": cannot write the plot's data");
  }
  const std::string command = shell_quoted(plot_python()) + " - --bench " + shell_quoted(data) +
                              " --out " + shell_quoted(partial) + " >&2";
  FILE* python = popen(command.c_str(), "w");
  bool drawn = false;
  if (python != nullptr) {
    const std::string script = phongcl::kernels::plot_source;
    drawn = std::fwrite(script.data(), 1, script.size(), python) == script.size();
    drawn = pclose(python) == 0 && drawn;
  }
  std::error_code ignored, renamed;
  fs::remove(data, ignored);
  if (drawn) fs::rename(partial, path, renamed);
  if (!drawn || renamed) {
    fs::remove(partial, ignored);
    throw phongcl::Error(path + ": bench/plot.py could not draw the plot (its error is above)");
  }
}

// Prints the stress table (docs/model.md: accuracy on adversarial inputs); false if a bounded
// row exceeds its mode's bound or produced a non-finite value.
bool print_stress(phongcl::Context& context, bool json) {
  const std::vector<phongcl::StressResult> results =
      phongcl::run_stress(context, {phongcl::Mode::precise, phongcl::Mode::fast});
  bool all_passed = true;
  nlohmann::json rows = nlohmann::json::array();
  if (!json) {
    std::printf("%-14s %-44s %-8s %10s %10s %10s %6s %s\n", "family", "case", "mode", "max rel",
                "mean rel", "max ulp", "bound", "result");
  }
  for (const phongcl::StressResult& r : results) {
    all_passed = all_passed && r.passed();
    const char* verdict = r.passed() ? (r.bounded ? "ok" : "report") : "FAIL";
    if (json) {
      rows.push_back({{"family", r.family},
                      {"case", r.name},
                      {"mode", phongcl::to_string(r.mode)},
                      {"max_rel_error", r.error.max_relative},
                      {"mean_rel_error", r.error.mean_relative},
                      {"max_ulps", r.error.max_ulps},
                      {"non_finite", r.error.non_finite},
                      {"bound", r.bounded ? phongcl::mode_error_bound(r.mode) : -1},
                      {"result", verdict}});
    } else {
      std::printf("%-14s %-44s %-8s %10.3g %10.3g %10.3g %6.0e %s\n", r.family.c_str(),
                  r.name.c_str(), phongcl::to_string(r.mode), r.error.max_relative,
                  r.error.mean_relative, r.error.max_ulps, phongcl::mode_error_bound(r.mode),
                  verdict);
    }
  }
  if (json) std::cout << rows.dump(2) << "\n";
  return all_passed;
}

// "precise 16 pixels x 64, fast 16 pixels x 64": pixels per work-item x work-group size.
std::string describe(const phongcl::DeviceSettings& settings) {
  auto one = [](const phongcl::KernelSettings& k) {
    return std::to_string(k.pixels_per_work_item) + " pixels x " +
           std::to_string(k.work_group_size);
  };
  return "precise " + one(settings.precise) + ", fast " + one(settings.fast);
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// The first option word that neither the tool nor its command has, with the nearest one
// the command has ("" if every option is known): CLI11 would report a required option
// missing before the misspelt one (render --gbufer says --gbuffer is required).
std::string unknown_option_message(CLI::App& app, int argc, char** argv) {
  const CLI::App* command = nullptr;
  for (int i = 1; i < argc && command == nullptr; ++i) {
    for (const CLI::App* c : app.get_subcommands({})) {
      if (c->get_name() == argv[i]) command = c;
    }
  }
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--") break;
    // Not an option: a value, a negative number among them.
    if (word.size() < 2 || word[0] != '-' || std::isdigit(static_cast<unsigned char>(word[1])) ||
        word[1] == '.') {
      continue;
    }
    const std::string name = word.substr(0, word.find('='));
    if (app.get_option_no_throw(name) != nullptr ||
        (command != nullptr && command->get_option_no_throw(name) != nullptr)) {
      continue;
    }
    std::string message = "unknown option '" + name + "'", nearest;
    std::size_t best = 3;  // suggest only a near miss
    for (const CLI::App* scope : std::initializer_list<const CLI::App*>{&app, command}) {
      if (scope == nullptr) continue;
      for (const CLI::Option* option : scope->get_options()) {
        for (const std::string& long_name : option->get_lnames()) {
          const std::size_t distance = edit_distance(name, "--" + long_name);
          if (distance < best) {
            best = distance;
            nearest = "--" + long_name;
          }
        }
      }
    }
    return nearest.empty() ? message : message + "; did you mean " + nearest + "?";
  }
  return "";
}

// The commands: for each, its options, the function adding them to its CLI11 command, and
// the function running it (its exit status; errors are thrown as phongcl::Error).

const char* const device_help =
    "OpenCL device: its index or PLATFORM:N such as pocl:0 or intel:0 (see 'phongcl info'); "
    "default: PHONGCL_DEVICE, else PoCL's first CPU device, else the first CPU device";
using DeviceOption = std::optional<std::string>;  // --device, or the default device

struct DemoOptions {
  std::string out = "demo.png", mode = "precise";
  phongcl::SaveOptions save;  // --exposure
  std::string gbuffer_out, scene_out;
  std::string light_type;  // "": the textbook scene
};

void add_demo_options(CLI::App* demo, DemoOptions& options) {
  demo->add_option("--out", options.out, "output image (.png, .jpg or .exr)");
  demo->add_option("--mode", options.mode, "reference, precise or fast");
  demo->add_option("--exposure", options.save.exposure, "exposure in stops for 8-bit outputs");
  demo->add_option("--gbuffer-out", options.gbuffer_out, "also write the demo's G-buffer (EXR)");
  demo->add_option("--scene-out", options.scene_out, "also write the demo's scene (JSON)");
  demo->add_option("--light-type", options.light_type,
                   "instead, the light-type figure: directional, spot or point")
      ->check(CLI::IsMember({"directional", "spot", "point"}));
}

int run_demo(const DemoOptions& demo, const DeviceOption& device) {
  const phongcl::Mode mode = phongcl::parse_mode(demo.mode);
  const phongcl::SceneAndGBuffer input =
      demo.light_type.empty()
          ? phongcl::make_demo()
          : phongcl::make_light_demo(phongcl::parse_light_type(demo.light_type));
  std::vector<std::string> outputs = {demo.out};
  for (const std::string* out : {&demo.gbuffer_out, &demo.scene_out}) {
    if (!out->empty()) outputs.push_back(*out);
  }
  prepare_outputs(outputs, {});
  phongcl::Context context = open_context(device);
  phongcl::save_image(context.shade(input.gbuffer, input.scene, mode), demo.out, demo.save);
  report_written("%s", demo.out.c_str());
  if (!demo.gbuffer_out.empty()) phongcl::save_gbuffer(input.gbuffer, demo.gbuffer_out);
  if (!demo.scene_out.empty()) phongcl::save_scene(input.scene, demo.scene_out);
  return 0;
}

struct RenderOptions {
  // Its files (patterns with --frames), --exposure, --compression and the limits; the
  // shade is made of the options below.
  phongcl::tool::FrameJob frame;
  std::string mode = "precise", aov;
  const CLI::Option* aov_option = nullptr;  // given: with a kind of AOV or without
  bool stats = false;
  double tolerance = 0;
  std::string frames, device_list;
  bool split_frame = false;
};

void add_render_options(CLI::App* render, RenderOptions& options) {
  phongcl::tool::FrameJob& frame = options.frame;
  render->add_option("--gbuffer", frame.gbuffer_path, "G-buffer EXR")->required();
  render->add_option("--scene", frame.scene_path, "scene JSON")->required();
  render->add_option("--out", frame.out, "output image (.exr, .png or .jpg)")->required();
  render->add_option("--mode", options.mode, "reference, precise or fast");
  options.aov_option =
      render
          ->add_option("--aov", options.aov,
                       "extra channels: '--aov' ambient, diffuse and specular (EXR); "
                       "'--aov lightcount' lights per culling tile (EXR channel and a "
                       "<out>.lightcount.png heat map); '--aov all' both")
          ->expected(0, 1)
          ->check(CLI::IsMember({"", "parts", "lightcount", "all"}));
  render->add_flag("--stats", options.stats,
                   "print pixel-light pairs evaluated and each stage's time");
  render
      ->add_option("--tolerance", options.tolerance,
                   "skip work that provably changes no pixel by more than this relative "
                   "amount (default 0: exact)")
      ->check(CLI::Range(0.0, 1.0));
  render->add_option("--exposure", frame.save.exposure, "exposure in stops for 8-bit outputs");
  render->add_option("--compression", frame.save.compression, "compression of EXR outputs")
      ->check(CLI::IsMember({"zip", "piz", "dwaa", "none"}))
      ->capture_default_str();
  render->add_option("--frames", options.frames,
                     "FIRST-LAST: paths are patterns with %04d for the frame number");
  render->add_flag("--split-frame", options.split_frame,
                   "under mpirun: cut the frame into bands of rows over the ranks, gathered and "
                   "written by rank 0");
  render->add_option("--devices", options.device_list,
                     "split each frame across devices: 'all' (of the platform) or 0,1,...");
  add_limit_options(render, frame.limits);
}

// The shade a render asks for, but for its statistics (with_stats).
phongcl::ShadeOptions shade_options(const RenderOptions& render) {
  phongcl::ShadeOptions options;
  options.mode = phongcl::parse_mode(render.mode);
  const bool aov = render.aov_option->count() > 0;
  options.aov = aov && render.aov != "lightcount";
  options.light_count_aov = aov && (render.aov == "lightcount" || render.aov == "all");
  options.tolerance = render.tolerance;
  return options;
}

// What a render refuses before it reads anything.
void check_render_options(const RenderOptions& render, const phongcl::tool::MpiJob& mpi) {
  if (render.aov_option->count() > 0 && !has_extension(render.frame.out, ".exr")) {
    throw phongcl::Error(render.frame.out +
                         ": --aov adds EXR channels, which a PNG or JPEG cannot hold; use "
                         "an .exr output");
  }
  if (mpi.active() && render.frames.empty() && !render.split_frame) {
    throw phongcl::Error("render under mpirun needs --frames FIRST-LAST or --split-frame");
  }
  if (render.split_frame && !render.frames.empty()) {
    throw phongcl::Error("render: give --frames or --split-frame, not both");
  }
}

// Every output and input of every frame, checked once before anything is written.
void prepare_render_outputs(const phongcl::tool::FrameJob& frame,
                            std::optional<std::pair<int, int>> frames) {
  std::vector<std::string> outputs = frame_paths(frame.out, frames);
  if (frame.shade.light_count_aov) {
    for (std::size_t i = 0, n = outputs.size(); i < n; ++i) {
      outputs.push_back(light_count_heat_map_path(outputs[i]));
    }
  }
  std::vector<std::string> inputs = frame_paths(frame.gbuffer_path, frames);
  for (std::string& scene : frame_paths(frame.scene_path, frames))
    inputs.push_back(std::move(scene));
  prepare_outputs(outputs, inputs);
}

// --frames: the library's sequence (each frame loaded and written while another is
// shaded), under mpirun dealt to the ranks.
int render_frames(const phongcl::tool::MpiJob& mpi, phongcl::DeviceGroup& devices,
                  const phongcl::tool::FrameJob& frame, std::pair<int, int> frames, bool stats) {
  phongcl::SequenceOptions sequence;
  sequence.gbuffer_pattern = frame.gbuffer_path;
  sequence.scene_pattern = frame.scene_path;
  sequence.out_pattern = frame.out;
  std::tie(sequence.first_frame, sequence.last_frame) = frames;
  sequence.shade = with_stats(frame.shade, stats);  // each frame's come to frame_written
  sequence.save = frame.save;
  sequence.limits = frame.limits;
  // Under mpirun the ranks share the terminal: no progress bar.
  if (!mpi.active()) sequence.progress = phongcl::tool::stderr_progress_bar();
  // Per frame, what a single render prints and writes besides the image.
  sequence.frame_written = [&](int number, const phongcl::Image& image,
                               const phongcl::ShadeStats& frame_stats) {
    if (frame.written) frame.written(image, phongcl::frame_path(frame.out, number));
    if (stats) {
      std::fprintf(stderr, "frame %d: ", number);
      print_stats(frame_stats, -1, -1);
    }
  };
  if (mpi.active()) return phongcl::tool::render_frames_over_ranks(mpi, devices, sequence);
  phongcl::render_sequence(devices, sequence);
  report_written("%d frames: %s", sequence.last_frame - sequence.first_frame + 1,
                 frame.out.c_str());
  return 0;
}

// An EXR is read, shaded and written band by band: neither the G-buffer nor the image is
// ever whole in memory.
int render_banded_exr(phongcl::DeviceGroup& devices, const phongcl::tool::FrameJob& frame,
                      bool stats) {
  const Clock::time_point load_start = Clock::now();
  const phongcl::Scene scene = phongcl::load_scene(frame.scene_path, frame.limits);
  const phongcl::ShadeStats shade_stats =
      phongcl::shade_file_to_exr(devices, frame.gbuffer_path, scene, with_stats(frame.shade, stats),
                                 frame.out, frame.save, frame.limits);
  report_written("%s", frame.out.c_str());
  if (stats) print_stats(shade_stats, -1, seconds_since(load_start), true);
  return 0;
}

// A PNG or JPEG, or an EXR with the light-count heat map (which needs the whole frame's
// tiles): the G-buffer and the image whole in memory.
int render_whole(phongcl::DeviceGroup& devices, const phongcl::tool::FrameJob& frame, bool stats) {
  const Clock::time_point load_start = Clock::now();
  const phongcl::Scene scene = phongcl::load_scene(frame.scene_path, frame.limits);
  const phongcl::GBuffer gbuffer = phongcl::load_gbuffer(frame.gbuffer_path, scene, frame.limits);
  const double seconds_load = seconds_since(load_start);
  phongcl::Image image;
  const phongcl::ShadeStats shade_stats =
      devices.shade(gbuffer, scene, with_stats(frame.shade, stats), image);
  const Clock::time_point save_start = Clock::now();
  phongcl::tool::write_frame(frame, image);
  if (stats) print_stats(shade_stats, seconds_load, seconds_since(save_start));
  return 0;
}

int run_render(const RenderOptions& render, const DeviceOption& device,
               const phongcl::tool::MpiJob& mpi) {
  phongcl::tool::FrameJob frame = render.frame;
  frame.shade = shade_options(render);
  if (frame.shade.light_count_aov) frame.written = save_light_count_heat_map;
  check_render_options(render, mpi);
  std::optional<std::pair<int, int>> frames;
  if (!render.frames.empty()) frames = phongcl::parse_frame_range(render.frames);
  prepare_render_outputs(frame, frames);
  phongcl::DeviceGroup devices = open_device_group(device, render.device_list);
  if (mpi.active() && render.split_frame) {
    return phongcl::tool::render_split_frame_over_ranks(mpi, devices, frame);
  }
  if (frames) return render_frames(mpi, devices, frame, *frames, render.stats);
  if (has_extension(frame.out, ".exr") && !frame.shade.light_count_aov) {
    return render_banded_exr(devices, frame, render.stats);
  }
  return render_whole(devices, frame, render.stats);
}

struct BenchOptions {
  std::string gbuffer, scene, synthetic, plot;
  int light_count = 64, repeat = 0;
  double budget = 5;
  std::vector<double> tolerances;
  unsigned seed = 1;
  float shininess = 24.5f, light_range = 0, floor_size = 20;
  std::string light_type = "point";
  std::vector<float> attenuation;
  bool colour_passes = false;
  std::string mode = "precise";
  const CLI::Option* mode_option = nullptr;  // given: that mode's row alone
  bool json = false;
  phongcl::Limits limits;
};

void add_bench_options(CLI::App* bench, BenchOptions& options) {
  bench->add_option("--gbuffer", options.gbuffer, "G-buffer EXR");
  bench->add_option("--scene", options.scene, "scene JSON");
  bench->add_option("--synthetic", options.synthetic, "WIDTHxHEIGHT of spheres on a ground plane");
  bench->add_option("--lights", options.light_count, "lights of the synthetic scene")
      ->check(CLI::Range(0, 1 << 20));
  bench->add_option("--seed", options.seed, "seed of the synthetic scene");
  bench->add_option("--shininess", options.shininess, "shininess of the synthetic scene")
      ->check(CLI::NonNegativeNumber);
  bench
      ->add_option("--light-range", options.light_range,
                   "give the synthetic lights ranges between a third of this and this")
      ->check(CLI::NonNegativeNumber);
  bench->add_option("--floor", options.floor_size, "side of the synthetic scene's floor")
      ->check(CLI::PositiveNumber);
  bench->add_option("--light-type", options.light_type, "type of the synthetic lights")
      ->check(CLI::IsMember({"point", "directional", "spot"}))
      ->capture_default_str();
  bench
      ->add_option("--attenuation", options.attenuation,
                   "C L Q: attenuation of the synthetic lights")
      ->expected(3);
  bench->add_flag("--colour-passes", options.colour_passes,
                  "give the synthetic G-buffer DiffCol and GlossCol passes the material names");
  bench
      ->add_option("--tolerance", options.tolerances,
                   "as for render: skip provably negligible work; without --mode, a list "
                   "(1e-4,1e-3) adds precise and fast rows for each")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 1.0));
  options.mode_option =
      bench->add_option("--mode", options.mode, "only this mode (default: every mode)");
  bench
      ->add_option("--repeat", options.repeat,
                   "rounds (default: until 101 or the --budget is spent)")
      ->check(CLI::Range(1, 100000));
  bench
      ->add_option("--budget", options.budget,
                   "seconds of timed rounds (at least 7) without --repeat")
      ->check(CLI::NonNegativeNumber);
  bench->add_flag("--json", options.json, "print one JSON object");
  bench->add_option("--plot", options.plot,
                    "also draw time against error into this PNG (python3 with matplotlib)");
  add_limit_options(bench, options.limits);
}

// --synthetic WxH made here, or --gbuffer and --scene read.
BenchInput bench_input(const BenchOptions& bench) {
  if (!bench.synthetic.empty()) {
    if (!bench.gbuffer.empty() || !bench.scene.empty()) {
      throw phongcl::Error("bench: give either --synthetic or --gbuffer and --scene");
    }
    phongcl::SyntheticOptions options;
    std::tie(options.width, options.height) = parse_size(bench.synthetic);
    options.light_count = bench.light_count;
    options.seed = bench.seed;
    options.shininess = bench.shininess;
    options.light_range = bench.light_range;
    options.floor_size = bench.floor_size;
    options.light_type = phongcl::parse_light_type(bench.light_type);
    if (!bench.attenuation.empty()) {
      options.attenuation = {bench.attenuation[0], bench.attenuation[1], bench.attenuation[2]};
    }
    options.colour_passes = bench.colour_passes;
    phongcl::SceneAndGBuffer made = phongcl::make_synthetic(options);
    return {std::move(made.gbuffer), std::move(made.scene), "synthetic " + bench.synthetic};
  }
  if (bench.gbuffer.empty() || bench.scene.empty()) {
    throw phongcl::Error("bench: give --gbuffer and --scene, or --synthetic WxH");
  }
  BenchInput input;
  input.scene = phongcl::load_scene(bench.scene, bench.limits);
  input.gbuffer = phongcl::load_gbuffer(bench.gbuffer, input.scene, bench.limits);
  input.name = bench.gbuffer;
  return input;
}

int run_bench(const BenchOptions& bench, const DeviceOption& device) {
  const phongcl::Mode mode = phongcl::parse_mode(bench.mode);
  const bool one_mode = bench.mode_option->count() > 0;
  const BenchInput input = bench_input(bench);
  if (one_mode && bench.tolerances.size() > 1) {
    throw phongcl::Error("bench: with --mode, give one --tolerance");
  }
  if (!bench.plot.empty()) check_plot_output(bench.plot, {bench.gbuffer, bench.scene});
  phongcl::Context context = open_context(device);
  std::vector<BenchRow> rows =
      bench_rows(context.device(), input,
                 one_mode ? std::optional<phongcl::Mode>(mode) : std::nullopt, bench.tolerances);
  BenchPlan plan;
  plan.repeat = bench.repeat;
  plan.budget = bench.budget;
  const int rounds = measure_rows(context, input, rows, plan);
  const nlohmann::json table = bench_json(input, context, rows, rounds);
  if (bench.json) {
    std::cout << (one_mode ? bench_one_mode_json(input, context, rows[0], rounds) : table).dump(2)
              << "\n";
  } else {
    print_bench_table(input, context, rows, rounds);
  }
  if (!bench.plot.empty()) {
    draw_plot(table, bench.plot);
    if (!bench.json) report_written("%s", bench.plot.c_str());
  }
  return 0;
}

int run_info() {
  for (const phongcl::DeviceInfo& device : phongcl::list_devices()) {
    std::printf(
        "device %d (%s): %s\n  platform: %s\n  version: %s\n  type: %s, %u compute units, %s\n",
        device.index, device.selector.c_str(), device.name.c_str(), device.platform.c_str(),
        device.version.c_str(), device.is_cpu ? "CPU" : "not CPU", device.compute_units,
        device.has_fp64 ? "fp64 (mode reference available)" : "no fp64");
    std::printf("  memory: %llu MiB, largest buffer %llu MiB\n",
                static_cast<unsigned long long>(device.global_memory_bytes >> 20),
                static_cast<unsigned long long>(device.max_allocation_bytes >> 20));
    const phongcl::DeviceSettings settings = phongcl::settings_for(device);
    std::printf("  kernel: ISA class %s; %s (%s)\n", phongcl::to_string(settings.isa).c_str(),
                describe(settings).c_str(), settings.source.c_str());
    if (device.platform == "Portable Computing Language") {
      std::printf("  worker threads: %s\n", phongcl::pocl_worker_placement().c_str());
    }
  }
  return 0;
}

struct TuneOptions {
  int rounds = 7;
};

void add_tune_options(CLI::App* tune, TuneOptions& options) {
  tune->add_option("--rounds", options.rounds, "interleaved rounds of every candidate")
      ->check(CLI::Range(1, 100));
}

// Measures the kernel settings' candidates on the device and stores the choice
// (docs/tuning.md); progress on stderr, the candidates' table on stdout.
int run_tune(const TuneOptions& tune, const DeviceOption& device) {
  phongcl::TuneOptions options;
  options.rounds = tune.rounds;
  options.progress = [](const std::string& what) {
    std::fprintf(stderr, "tune: %s\n", what.c_str());
  };
  const phongcl::TuneResult result =
      phongcl::tune_device(open_context(device).device().index, options);
  std::printf("%-8s %10s %10s %12s\n", "mode", "pixels", "group", "median s");
  for (const phongcl::TuneCandidate& c : result.candidates) {
    std::printf("%-8s %10d %10d %12.6f%s\n", phongcl::to_string(c.mode),
                c.settings.pixels_per_work_item, c.settings.work_group_size, c.seconds_median,
                c.is_default ? "  (class default)" : "");
  }
  std::printf("chosen: %s, ISA class %s; stored in %s\n", describe(result.chosen).c_str(),
              phongcl::to_string(result.chosen.isa).c_str(), phongcl::tuning_file().c_str());
  return 0;
}

struct StressOptions {
  bool json = false;
};

void add_stress_options(CLI::App* stress, StressOptions& options) {
  stress->add_flag("--json", options.json, "print one JSON array");
}

// Exit 3 where a bound fails.
int run_stress(const StressOptions& stress, const DeviceOption& device) {
  phongcl::Context context = open_context(device);
  return print_stress(context, stress.json) ? 0 : 3;
}

// Every command's options, as the command line sets them.
struct ToolOptions {
  DeviceOption device;  // --device, before the command or after it
  DemoOptions demo;
  RenderOptions render;
  BenchOptions bench;
  TuneOptions tune;
  StressOptions stress;
};

void add_commands(CLI::App& app, ToolOptions& options) {
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", std::string("phongcl ") + PHONGCL_VERSION);
  app.option_defaults()->always_capture_default();  // help shows every default
  app.add_option("--device", options.device, device_help);
  add_demo_options(app.add_subcommand("demo", "render the embedded textbook scene (no inputs)"),
                   options.demo);
  add_render_options(app.add_subcommand("render", "shade a G-buffer with a scene"), options.render);
  add_bench_options(
      app.add_subcommand(
          "bench", "time against error: every mode (or one) on one input, warm, in one table"),
      options.bench);
  app.add_subcommand("info", "list OpenCL platforms and devices");
  add_tune_options(
      app.add_subcommand(
          "tune", "measure the kernel settings on a device and keep the fastest (docs/tuning.md)"),
      options.tune);
  add_stress_options(
      app.add_subcommand(
          "stress", "error table of every mode on adversarial inputs (exit 3 if a bound fails)"),
      options.stress);
  for (const char* name : {"demo", "render", "bench", "stress", "tune"}) {
    app.get_subcommand(name)->add_option("--device", options.device, device_help);
  }
}

// Parses the command line; where that is all there is to do (help, the version, a command
// line in error, or a bare 'phongcl', which shows what it can do), the exit status.
std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv,
                                      const phongcl::tool::MpiJob& mpi) {
  // The first word must name a command: say which exist (CLI11 would only say that the
  // word was not expected).
  const std::vector<CLI::App*> commands = app.get_subcommands({});
  if (argc >= 2 && argv[1][0] != '-' &&
      std::none_of(commands.begin(), commands.end(),
                   [&](const CLI::App* command) { return command->get_name() == argv[1]; })) {
    std::string names;
    for (std::size_t c = 0; c < commands.size(); ++c) {
      names += (c == 0 ? "" : c + 1 == commands.size() ? " or " : ", ") + commands[c]->get_name();
    }
    // Through Error, which caps what it echoes (docs/hardening.md), as every message.
    report_error(mpi, phongcl::Error("unknown command '" + std::string(argv[1]) + "' (expected " +
                                     names + "; see phongcl --help)")
                          .what());
    return 1;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForVersion& version) {
    return app.exit(version);
  } catch (const CLI::ParseError& error) {
    const std::string unknown = unknown_option_message(app, argc, argv);
    report_error(mpi, phongcl::Error((unknown.empty() ? std::string(error.what()) : unknown) +
                                     " (see phongcl " +
                                     (argc >= 2 && argv[1][0] != '-' ? argv[1] : "") + " --help)")
                          .what());
    return 1;
  }
  if (app.get_subcommands().empty()) {
    std::cout << app.help();
    return 0;
  }
  return std::nullopt;
}

// Runs the parsed command; an error ends it in its one line and exit status 1.
int run_command(const std::string& command, const ToolOptions& options,
                const phongcl::tool::MpiJob& mpi) {
  try {
    if (command == "demo") return run_demo(options.demo, options.device);
    if (command == "render") return run_render(options.render, options.device, mpi);
    if (command == "bench") return run_bench(options.bench, options.device);
    if (command == "info") return run_info();
    if (command == "tune") return run_tune(options.tune, options.device);
    if (command == "stress") return run_stress(options.stress, options.device);
  } catch (const phongcl::Error& error) {
    report_error(mpi, error.what(), MetBy::every_rank);
  } catch (const std::bad_alloc&) {
    report_error(mpi, "out of memory");
  } catch (const std::exception& error) {
    report_error(mpi, std::string("unexpected error: ") + error.what());
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  end_on_signals_without_temporaries();  // before this program starts a thread
  // Under mpirun every rank runs this; an error every rank meets alike is printed by
  // rank 0 alone.
  phongcl::tool::MpiJob mpi(argc, argv);
  CLI::App app{"phongcl: Phong deferred shading of G-buffers with OpenCL"};
  ToolOptions options;
  add_commands(app, options);
  if (const std::optional<int> status = parse_command_line(app, argc, argv, mpi)) return *status;
  return run_command(app.get_subcommands().front()->get_name(), options, mpi);
}
