// Per-device kernel settings (docs/tuning.md): class defaults, the tuning file, the tuner.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <phongcl/context.hpp>
#include <phongcl/detail/measure.hpp>  // median, as the benchmarks take it
#include <phongcl/error.hpp>
#include <phongcl/scenes.hpp>
#include <phongcl/tuning.hpp>
#include <set>
#include <sstream>

#include "atomic_file.hpp"

namespace phongcl {
namespace {

constexpr int kFileFormat = 1;
// A tuned candidate replaces the class default only where it is at least this much
// faster: within the machine's noise the default stays.
constexpr double kRequiredGain = 0.02;

std::mutex tuning_mutex;
std::optional<std::string> file_override;  // set_tuning_file; guarded by tuning_mutex
std::set<std::string> warned_files;        // one warning per file and process

void warn_once(const std::string& file, const std::string& problem, IsaClass isa) {
  std::lock_guard<std::mutex> lock(tuning_mutex);
  if (!warned_files.insert(file).second) return;
  std::fprintf(stderr, "phongcl: warning: tuning file %s: %s; using the %s defaults\n",
               file.c_str(), problem.c_str(), to_string(isa).c_str());
}

bool valid(const KernelSettings& s) {
  const int w = s.pixels_per_work_item;
  return (w == 4 || w == 8 || w == 16) && s.work_group_size >= 1 && s.work_group_size <= 4096;
}

nlohmann::json to_json(const KernelSettings& s) {
  return {{"pixels_per_work_item", s.pixels_per_work_item}, {"work_group_size", s.work_group_size}};
}

KernelSettings kernel_settings_from(const nlohmann::json& j) {
  KernelSettings s;
  s.pixels_per_work_item = j.at("pixels_per_work_item").get<int>();
  s.work_group_size = j.at("work_group_size").get<int>();
  if (!valid(s)) throw Error("settings out of range");
  return s;
}

// The fields that say which device, driver and library an entry was measured for.
nlohmann::json identity_of(const DeviceInfo& device) {
  return {{"platform", device.platform},
          {"device", device.name},
          {"driver", device.driver_version},
          {"library", PHONGCL_VERSION}};
}

bool same_identity(const nlohmann::json& entry, const nlohmann::json& identity) {
  for (const auto& [key, value] : identity.items()) {
    if (!entry.contains(key) || entry.at(key) != value) return false;
  }
  return true;
}

nlohmann::json read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot be read");
  nlohmann::json file = nlohmann::json::parse(in);  // throws on malformed text
  if (!file.is_object() || file.value("phongcl_tuning", 0) != kFileFormat ||
      !file.contains("devices") || !file.at("devices").is_array()) {
    throw Error("not a phongcl tuning file of format " + std::to_string(kFileFormat));
  }
  return file;
}

// Holds an exclusive lock on "<file>.lock" while tuners read, merge and write the file, so
// that two processes tuning at once keep both their entries.
class FileLock {
 public:
  explicit FileLock(const std::string& path)
      : fd_(::open((path + ".lock").c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644)) {
    if (fd_ < 0) throw Error(path + ".lock: cannot be created");
    ::flock(fd_, LOCK_EX);
  }
  ~FileLock() { ::close(fd_); }  // closing releases the lock
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

void store(const std::string& path, const DeviceInfo& device, const DeviceSettings& settings) {
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
  FileLock lock(path);
  nlohmann::json file = {{"phongcl_tuning", kFileFormat}, {"devices", nlohmann::json::array()}};
  if (std::filesystem::exists(path, ec)) {
    try {
      file = read_file(path);
    } catch (const std::exception&) {
      // a corrupt file is replaced by one holding this entry alone
    }
  }
  const nlohmann::json identity = identity_of(device);
  nlohmann::json kept = nlohmann::json::array();
  for (const nlohmann::json& entry : file.at("devices")) {
    // Entries of this device with another driver or library are stale: dropped with it.
    const bool same_device = entry.is_object() && entry.value("platform", "") == device.platform &&
                             entry.value("device", "") == device.name;
    if (!same_device) kept.push_back(entry);
  }
  nlohmann::json entry = identity;
  entry["isa"] = to_string(settings.isa);
  entry["precise"] = to_json(settings.precise);
  entry["fast"] = to_json(settings.fast);
  kept.push_back(entry);
  file["devices"] = kept;
  detail::write_atomically(path, [&](const std::string& target) {
    std::ofstream out(target, std::ios::binary | std::ios::trunc);
    out << file.dump(2) << '\n';
    out.close();
    if (!out) throw Error(path + ": cannot write the tuning file");
  });
}

}  // namespace

std::string to_string(IsaClass isa) {
  switch (isa) {
    case IsaClass::avx512:
      return "avx512";
    case IsaClass::avx2:
      return "avx2";
    case IsaClass::sse:
      return "sse";
    case IsaClass::neon:
      return "neon";
    case IsaClass::unknown:
      break;
  }
  return "unknown";
}

IsaClass isa_class_of(const DeviceInfo& device) {
  if (!device.is_cpu) return IsaClass::unknown;
    // A CPU device compiles for the CPU it runs on, this one (PoCL names its target in the
    // device name, e.g. pthread-skylake-avx512; Intel's runtime names the CPU).
#if defined(__x86_64__) || defined(__i386__)
  if (__builtin_cpu_supports("avx512f")) return IsaClass::avx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return IsaClass::avx2;
  return IsaClass::sse;
#elif defined(__aarch64__) || defined(__ARM_NEON)
  return IsaClass::neon;
#else
  return IsaClass::unknown;
#endif
}

DeviceSettings default_settings(IsaClass isa) {
  // Measured per class with `phongcl tune` (docs/tuning.md).
  DeviceSettings settings;
  settings.isa = isa;
  settings.source = "defaults for " + to_string(isa);
  // avx512, avx2 and unknown: 16 pixels (the settings of old, the fastest on both classes
  // measured); sse and neon: 8, half of AVX2's registers.
  const int width = isa == IsaClass::sse || isa == IsaClass::neon ? 8 : 16;
  settings.precise = {width, 64};
  settings.fast = {width, 64};
  return settings;
}

std::string tuning_file() {
  {
    std::lock_guard<std::mutex> lock(tuning_mutex);
    if (file_override) return *file_override;
  }
  if (const char* chosen = std::getenv("PHONGCL_TUNING_FILE"); chosen != nullptr && *chosen) {
    return std::string(chosen) == "off" ? std::string() : std::string(chosen);
  }
  if (const char* cache = std::getenv("XDG_CACHE_HOME"); cache != nullptr && *cache == '/') {
    return std::string(cache) + "/phongcl/tuning.json";
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home == '/') {
    return std::string(home) + "/.cache/phongcl/tuning.json";
  }
  return {};
}

void set_tuning_file(const std::string& path) {
  std::lock_guard<std::mutex> lock(tuning_mutex);
  file_override = path;
}

DeviceSettings settings_for(const DeviceInfo& device) {
  DeviceSettings settings = default_settings(isa_class_of(device));
  const std::string path = tuning_file();
  std::error_code ec;
  if (path.empty() || !std::filesystem::exists(path, ec)) return settings;
  try {
    const nlohmann::json file = read_file(path);
    const nlohmann::json identity = identity_of(device);
    for (const nlohmann::json& entry : file.at("devices")) {
      if (!entry.is_object() || !same_identity(entry, identity)) continue;
      settings.precise = kernel_settings_from(entry.at("precise"));
      settings.fast = kernel_settings_from(entry.at("fast"));
      settings.source = "tuned: " + path;
      return settings;
    }
    for (const nlohmann::json& entry : file.at("devices")) {
      if (entry.is_object() && entry.value("platform", "") == device.platform &&
          entry.value("device", "") == device.name) {
        warn_once(path,
                  "its entry for " + device.name +
                      " was measured with another driver or library version (run "
                      "phongcl tune again)",
                  settings.isa);
        break;
      }
    }
  } catch (const std::exception& error) {
    settings = default_settings(settings.isa);
    warn_once(path, std::string("unusable (") + error.what() + ")", settings.isa);
  }
  return settings;
}

TuneResult tune_device(int device_index, const TuneOptions& options) {
  Context context(device_index);
  const DeviceInfo& device = context.device();
  const DeviceSettings defaults = default_settings(isa_class_of(device));
  SyntheticOptions synthetic;
  synthetic.width = options.width;
  synthetic.height = options.height;
  synthetic.light_count = options.light_count;
  const SceneAndGBuffer input = make_synthetic(synthetic);

  TuneResult result;
  for (Mode mode : {Mode::precise, Mode::fast}) {
    for (int width : {4, 8, 16}) {
      for (int group : {16, 32, 64, 128}) {
        TuneCandidate candidate;
        candidate.mode = mode;
        candidate.settings = {width, group};
        candidate.is_default = candidate.settings == defaults.of(mode);
        result.candidates.push_back(candidate);
      }
    }
  }
  auto shade_with = [&](const TuneCandidate& candidate, Image& image) {
    DeviceSettings settings = defaults;
    (candidate.mode == Mode::fast ? settings.fast : settings.precise) = candidate.settings;
    context.use_settings(settings);
    ShadeOptions shade_options;
    shade_options.mode = candidate.mode;
    const auto start = std::chrono::steady_clock::now();
    context.shade(input.gbuffer, input.scene, shade_options, image);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  auto report = [&](const std::string& what) {
    if (options.progress) options.progress(what);
  };
  std::vector<std::vector<double>> seconds(result.candidates.size());
  std::vector<Image> images(result.candidates.size());
  for (std::size_t i = 0; i < result.candidates.size(); ++i) {  // builds, warm-ups
    const TuneCandidate& c = result.candidates[i];
    report(std::string("building ") + to_string(c.mode) + " " +
           std::to_string(c.settings.pixels_per_work_item) + " pixels x " +
           std::to_string(c.settings.work_group_size));
    shade_with(c, images[i]);
  }
  for (int round = 0; round < std::max(1, options.rounds); ++round) {
    report("round " + std::to_string(round + 1) + " of " + std::to_string(options.rounds));
    for (std::size_t i = 0; i < result.candidates.size(); ++i) {
      seconds[i].push_back(shade_with(result.candidates[i], images[i]));
    }
  }
  context.use_settings(settings_for(device));

  result.chosen = defaults;
  for (Mode mode : {Mode::precise, Mode::fast}) {
    double default_seconds = 0, best_seconds = 0;
    KernelSettings best;
    for (std::size_t i = 0; i < result.candidates.size(); ++i) {
      TuneCandidate& c = result.candidates[i];
      if (c.mode != mode) continue;
      c.seconds_median = detail::median(seconds[i]);
      if (c.is_default) default_seconds = c.seconds_median;
      if (best_seconds == 0 || c.seconds_median < best_seconds) {
        best_seconds = c.seconds_median;
        best = c.settings;
      }
    }
    if (best_seconds < default_seconds * (1 - kRequiredGain)) {
      (mode == Mode::fast ? result.chosen.fast : result.chosen.precise) = best;
    }
  }
  result.chosen.source.clear();
  if (options.store) {
    const std::string path = tuning_file();
    if (path.empty())
      throw Error("no tuning file to store the result in (PHONGCL_TUNING_FILE=off)");
    store(path, device, result.chosen);
    result.chosen.source = "tuned: " + path;
  }
  return result;
}

}  // namespace phongcl
