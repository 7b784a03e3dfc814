// The million-light floor of phongcl_many_lights (make_light_field: ranged lights of 25 per
// unit area) from files, as a user has it. Two tables:
// - scene files: save_scene and load_scene per light count (one thread: wall and CPU
//   seconds, MB/s), to show that both grow linearly with the file;
// - the whole job: the scene and a size x size G-buffer written to --dir, then read back and
//   shaded stage by stage as `phongcl render` does (scene load, G-buffer load, culling, the
//   shade's other stages, the EXR written), with the command line that renders the same
//   files. The files stay in --dir for that command.
#include <time.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <phongcl/phongcl.hpp>
#include <phongcl/testing/measure.hpp>
#include <string>
#include <vector>

#include "json_table.hpp"

namespace {

double seconds_of_cpu() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Wall and CPU seconds of `f`.
template <class F>
std::pair<double, double> timed(F&& f) {
  const double cpu = seconds_of_cpu();
  const auto start = std::chrono::steady_clock::now();
  f();
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
          seconds_of_cpu() - cpu};
}

phongcl::Limits limits_for(int lights) {
  phongcl::Limits limits;
  limits.max_lights = std::max<std::size_t>(limits.max_lights, std::size_t(lights));
  limits.max_scene_bytes = std::size_t(1) << 32;
  return limits;
}

// save_scene and load_scene of `lights` lights, `repeat` times each (medians).
nlohmann::json scene_row(int lights, int repeat, const std::string& dir) {
  phongcl::LightFieldOptions options;
  options.width = options.height = 1;  // the G-buffer is not needed here
  options.light_count = lights;
  const phongcl::Scene scene = phongcl::make_light_field(options).scene;
  const std::string file = dir + "/scene_" + std::to_string(lights) + ".json";
  std::vector<double> save_wall, save_cpu, load_wall, load_cpu;
  for (int r = 0; r < repeat; ++r) {
    const auto [wall, cpu] = timed([&] { phongcl::save_scene(scene, file); });
    save_wall.push_back(wall);
    save_cpu.push_back(cpu);
  }
  for (int r = 0; r < repeat; ++r) {
    phongcl::Scene loaded;
    const auto [wall, cpu] = timed([&] { loaded = phongcl::load_scene(file, limits_for(lights)); });
    load_wall.push_back(wall);
    load_cpu.push_back(cpu);
    if (loaded.lights.size() != scene.lights.size() ||
        loaded.lights.back().position != scene.lights.back().position) {
      throw phongcl::Error(file + ": read back differently");
    }
  }
  const double megabytes = double(std::filesystem::file_size(file)) / 1e6;
  std::filesystem::remove(file);
  const double load = phongcl::median(load_wall), save = phongcl::median(save_wall);
  std::printf("%10d %9.1f %9.3f %9.3f %9.0f %9.3f %9.3f %9.0f %10.0f\n", lights, megabytes, load,
              phongcl::median(load_cpu), megabytes / phongcl::median(load_cpu), save,
              phongcl::median(save_cpu), megabytes / phongcl::median(save_cpu),
              1e9 * phongcl::median(load_cpu) / lights);
  return {{"lights", lights},     {"megabytes", megabytes},
          {"seconds_load", load}, {"seconds_load_cpu", phongcl::median(load_cpu)},
          {"seconds_save", save}, {"seconds_save_cpu", phongcl::median(save_cpu)}};
}

// The whole job from files for `lights` lights on a size x size floor.
nlohmann::json job_row(phongcl::Context& context, int lights, int size, const std::string& dir) {
  const std::string stem = dir + "/field_" + std::to_string(lights);
  const std::string scene_file = stem + ".json", gbuffer_file = stem + "_g.exr";
  const std::string out_file = stem + "_out.exr";
  {
    phongcl::LightFieldOptions options;
    options.width = options.height = size;
    options.light_count = lights;
    const phongcl::SceneAndGBuffer input = phongcl::make_light_field(options);
    phongcl::save_scene(input.scene, scene_file);
    phongcl::save_gbuffer(input.gbuffer, gbuffer_file);
  }
  const phongcl::Limits limits = limits_for(lights);
  phongcl::Scene scene;
  phongcl::GBuffer gbuffer;
  phongcl::Image image;
  phongcl::ShadeStats stats;
  phongcl::ShadeOptions options;
  options.collect_stats = true;
  const auto start = std::chrono::steady_clock::now();
  const double scene_s = timed([&] { scene = phongcl::load_scene(scene_file, limits); }).first;
  const double gbuffer_s =
      timed([&] {
        gbuffer = phongcl::load_gbuffer(gbuffer_file, limits, phongcl::colour_passes_used(scene));
      }).first;
  const double shade_s =
      timed([&] { stats = context.shade(gbuffer, scene, options, image); }).first;
  const double save_s = timed([&] { phongcl::save_image(image, out_file); }).first;
  const double whole =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double megabytes = double(std::filesystem::file_size(scene_file)) / 1e6;
  std::printf("%10d %9.1f %9.3f %9.3f %9.3f %9.3f %9.3f %9.3f %9.3f %9.2f\n", lights, megabytes,
              scene_s, gbuffer_s, stats.seconds_cull, stats.seconds_build, stats.seconds_kernel,
              shade_s - stats.seconds_cull - stats.seconds_build - stats.seconds_kernel, save_s,
              whole);
  std::printf("%10s phongcl render --gbuffer %s --scene %s --out %s --max-lights %d --stats\n", "",
              gbuffer_file.c_str(), scene_file.c_str(), out_file.c_str(), lights);
  return {{"lights", lights},
          {"scene_megabytes", megabytes},
          {"seconds_scene_load", scene_s},
          {"seconds_gbuffer_load", gbuffer_s},
          {"seconds_cull", stats.seconds_cull},
          {"seconds_build", stats.seconds_build},
          {"seconds_kernel", stats.seconds_kernel},
          {"seconds_shade", shade_s},
          {"seconds_save", save_s},
          {"seconds_whole", whole},
          {"pairs_evaluated", stats.pairs_evaluated},
          {"tile_size", stats.tile_size},
          {"tile_rows", stats.tile_rows}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"phongcl_scene_files: the many-light floor read from and written to files"};
  std::vector<int> scene_lights = {10000, 20000, 40000, 80000, 1000000};
  std::vector<int> job_lights = {4096, 65536, 1000000};
  int size = 2048, repeat = 3;
  std::string dir = "bench/results/scene_files", out = "bench/results/scene_files.json";
  app.add_option("--lights", scene_lights, "light counts of the scene-file rows (none: skip)")
      ->delimiter(',');
  app.add_option("--job-lights", job_lights, "light counts of the whole-job rows (none: skip)")
      ->delimiter(',');
  app.add_option("--size", size, "the whole job's G-buffer width and height")
      ->check(CLI::PositiveNumber);
  app.add_option("--repeat", repeat, "saves and loads per scene-file row (median)")
      ->check(CLI::PositiveNumber);
  app.add_option("--dir", dir, "where the files are written (the whole job's are kept)");
  app.add_option("--out", out, "JSON output file");
  CLI11_PARSE(app, argc, argv);
  try {
    phongcl::bench::prepare_json_table(out);
    std::filesystem::create_directories(dir);
    nlohmann::json scene_rows = nlohmann::json::array(), job_rows = nlohmann::json::array();
    std::printf("scene files, one thread (CPU s: the process's CPU time)\n");
    std::printf("%10s %9s %9s %9s %9s %9s %9s %9s %10s\n", "lights", "MB", "load s", "load CPU",
                "MB/s CPU", "save s", "save CPU", "MB/s CPU", "ns/light");
    for (int lights : scene_lights) {
      if (lights > 0) scene_rows.push_back(scene_row(lights, repeat, dir));
    }
    phongcl::Context context;
    std::printf("\nthe whole job from files, %dx%d, precise, device %s\n", size, size,
                context.device().name.c_str());
    std::printf("%10s %9s %9s %9s %9s %9s %9s %9s %9s %9s\n", "lights", "scene MB", "scene s",
                "gbuffer s", "cull s", "build s", "kernel s", "other s", "save s", "whole s");
    for (int lights : job_lights) {
      if (lights > 0) job_rows.push_back(job_row(context, lights, size, dir));
    }
    phongcl::bench::write_json_table(out, nlohmann::json{{"device", context.device().name},
                                                         {"size", size},
                                                         {"scene_files", scene_rows},
                                                         {"whole_job", job_rows}});
  } catch (const std::exception& error) {
    std::cerr << "phongcl_scene_files: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
