// Not a stable API (docs/api.md, "Detail API"): what the library measures of itself, for
// its own tests, benchmarks and tuner. Names and signatures may change in any version.
// Not included by <phongcl/phongcl.hpp>.
#pragma once

#include <algorithm>
#include <cstddef>
#include <phongcl/export.hpp>
#include <phongcl/types.hpp>
#include <vector>

namespace phongcl {
class Context;
}

namespace phongcl::detail {

// Number of program builds done by this process (cache misses).
PHONGCL_API std::size_t program_build_count();

// The median of `values` (the mean of the two middle ones for an even count); 0 if empty.
// The tuner's statistic (tune_device), and the benchmarks' so that they report the same.
inline double median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// The shading kernel's device time on `context`, in seconds, for benchmarks: uploads once,
// then runs the kernel `repeat` times without reading back and returns each run's time (from
// its profiling event). `result`, when given, receives the image, read back once at the end.
PHONGCL_API std::vector<double> time_kernel(Context& context, const GBuffer& gbuffer,
                                            const Scene& scene, const ShadeOptions& options,
                                            int repeat, Image* result = nullptr);
inline std::vector<double> time_kernel(Context& context, const GBuffer& gbuffer, const Scene& scene,
                                       Mode mode, int repeat) {
  ShadeOptions options;
  options.mode = mode;
  return time_kernel(context, gbuffer, scene, options, repeat);
}

}  // namespace phongcl::detail
