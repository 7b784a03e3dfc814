#pragma once

#include <cstdint>
#include <memory>
#include <phongcl/export.hpp>
#include <phongcl/tuning.hpp>
#include <phongcl/types.hpp>
#include <string>
#include <vector>

namespace phongcl {

namespace detail {
struct ContextAccess;  // phongcl/detail/measure.hpp's way to a context's queues (time_kernel)
}

struct DeviceInfo {
  int index = 0;         // position in list_devices(), as used by --device / PHONGCL_DEVICE
  std::string selector;  // the same device as PLATFORM:N, for example "pocl:0" or "intel:0"
  std::string platform;
  std::string name;
  std::string version;
  std::string driver_version;  // CL_DRIVER_VERSION: tuned settings are kept per driver
  bool is_cpu = false;
  bool has_fp64 = false;
  unsigned compute_units = 0;
  std::uint64_t global_memory_bytes = 0;   // CL_DEVICE_GLOBAL_MEM_SIZE
  std::uint64_t max_allocation_bytes = 0;  // CL_DEVICE_MAX_MEM_ALLOC_SIZE: the largest buffer
};

// All OpenCL devices of all platforms, in a stable order. Throws Error (saying what to
// install) when there is no OpenCL platform at all.
PHONGCL_API std::vector<DeviceInfo> list_devices();

// Where PoCL's CPU worker threads run in this process, as `phongcl info` prints it: pinned
// one to a CPU (POCL_AFFINITY=1, which phongcl sets before OpenCL starts unless the
// environment sets POCL_AFFINITY or a thread count, or the process may not run on every
// CPU: docs/tuning.md), or why not. Fixed by the first call that looks for devices.
PHONGCL_API std::string pocl_worker_placement();

// The list_devices() index of a device named as --device and PHONGCL_DEVICE name it: a
// bare index ("1"), or PLATFORM:N, the N-th device of the first platform whose name or
// ICD suffix starts with PLATFORM, case ignored ("intel:0", "pocl:0", "portable:1").
// Throws Error naming the text when it is neither, or names no device.
PHONGCL_API int device_index(const std::string& name);

// Owns one OpenCL context, device and command queue, and builds programs through a
// process-wide cache (keyed by device, build options and source), so a second context
// on the same device and a second shade build nothing.
class PHONGCL_API Context {
 public:
  // The device named by PHONGCL_DEVICE if set (as device_index() reads it), else the
  // default device: PoCL's first CPU device where there is one, else the first CPU device,
  // else device 0.
  Context();
  explicit Context(int device_index);
  explicit Context(const std::string& device_name);  // Context(device_index(device_name))
  ~Context();
  Context(Context&&) noexcept;
  Context& operator=(Context&&) noexcept;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceInfo& device() const;
  // The kernel settings this context's shades use (phongcl/tuning.hpp): settings_for(device())
  // when it was made. use_settings replaces them for the shades that start after it (the
  // tuner's way to measure candidates); a shade in flight keeps the ones it started with.
  DeviceSettings settings() const;
  void use_settings(const DeviceSettings& settings);

  Image shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options = {});
  Image shade(const GBuffer& gbuffer, const Scene& scene, Mode mode);
  // The same into `image`, whose memory is reused where it is large enough: shading one
  // frame after another into the same Image (relighting a G-buffer) allocates nothing.
  // Returns what the shade did (ShadeStats; the pairs and stages with
  // options.collect_stats). On an error the contents of `image` are unspecified.
  ShadeStats shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options,
                   Image& image);

 private:
  friend struct detail::ContextAccess;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Drops every cached program (all contexts).
PHONGCL_API void clear_program_cache();

}  // namespace phongcl
