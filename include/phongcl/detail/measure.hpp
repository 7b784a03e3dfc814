// Not a stable API (docs/api.md, "Detail API"): what the library measures of itself, for
// its own tests, benchmarks and tuner. Names and signatures may change in any version.
// Not included by <phongcl/phongcl.hpp>.
#pragma once

#include <algorithm>
#include <cstddef>
#include <phongcl/export.hpp>
#include <vector>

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

}  // namespace phongcl::detail
