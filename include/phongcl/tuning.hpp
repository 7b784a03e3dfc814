// The kernel's tunable choices per device (docs/tuning.md): a default per ISA class,
// refined by measurement on the device (`phongcl tune`, tune_device) and kept per device,
// driver and library version in the user's cache directory.
#pragma once

#include <functional>
#include <phongcl/export.hpp>
#include <phongcl/types.hpp>
#include <string>
#include <vector>

namespace phongcl {

struct DeviceInfo;

// The vector instruction set a CPU device compiles for; `unknown` for other devices.
enum class IsaClass { avx512, avx2, sse, neon, unknown };
PHONGCL_API std::string to_string(IsaClass isa);
PHONGCL_API IsaClass isa_class_of(const DeviceInfo& device);

// What one mode's kernel is built and launched with.
struct KernelSettings {
  int pixels_per_work_item = 16;  // the kernel's WIDTH: 4, 8 or 16 (divides 16, see lay_out)
  int work_group_size = 64;       // work-items per work-group (capped by the kernel's limit)
  bool operator==(const KernelSettings& other) const {
    return pixels_per_work_item == other.pixels_per_work_item &&
           work_group_size == other.work_group_size;
  }
};

// What a device runs with: precise and fast each have their settings (reference keeps
// 8 doubles a work-item and the class's work-group size); `source` says where they came
// from ("defaults for avx2", or the tuning file that holds them).
struct DeviceSettings {
  IsaClass isa = IsaClass::unknown;
  KernelSettings precise;
  KernelSettings fast;
  std::string source;
  const KernelSettings& of(Mode mode) const { return mode == Mode::fast ? fast : precise; }
};

// The class defaults alone, measured per class (docs/tuning.md).
PHONGCL_API DeviceSettings default_settings(IsaClass isa);

// The settings a Context on this device uses: its entry in the tuning file where one
// exists for this device, driver and library version, else the class defaults. A missing,
// unreadable, corrupt or stale file never fails: it gives the defaults, with one warning
// line on stderr per file and process where the file exists but cannot be used.
PHONGCL_API DeviceSettings settings_for(const DeviceInfo& device);

// The tuning file: PHONGCL_TUNING_FILE if set ("off": none), else
// $XDG_CACHE_HOME/phongcl/tuning.json, else ~/.cache/phongcl/tuning.json. set_tuning_file
// overrides both for this process (an empty path: none, the class defaults everywhere).
PHONGCL_API std::string tuning_file();
PHONGCL_API void set_tuning_file(const std::string& path);

// One candidate the tuner measured: its settings and the median whole-shade time.
struct TuneCandidate {
  Mode mode = Mode::precise;
  KernelSettings settings;
  double seconds_median = 0;
  bool is_default = false;
};

struct TuneResult {
  DeviceSettings chosen;  // source: the file it was stored in ("" where not stored)
  std::vector<TuneCandidate> candidates;
};

struct TuneOptions {
  int rounds = 7;     // interleaved rounds of every candidate
  bool store = true;  // write the result into tuning_file()
  int width = 512;    // the synthetic scene measured
  int height = 512;
  int light_count = 64;
  // Called before each candidate's first measurement and once per round.
  std::function<void(const std::string& what)> progress;
};

// Measures every candidate of each choice on device `device_index` (whole shades of a
// synthetic scene, candidates interleaved in rounds), keeps a candidate over the class
// default only where its median is at least 2 % faster, and stores the choice.
PHONGCL_API TuneResult tune_device(int device_index, const TuneOptions& options = {});

}  // namespace phongcl
