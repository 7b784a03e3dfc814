// Support for tests and benchmarks, not for shading: counters of what the library did and
// the statistic the benchmarks report. Not included by <phongcl/phongcl.hpp>.
#pragma once

#include <algorithm>
#include <cstddef>
#include <phongcl/export.hpp>
#include <vector>

namespace phongcl {

// Number of program builds done by this process (cache misses).
PHONGCL_API std::size_t program_build_count();

// The median of `values` (the mean of the two middle ones for an even count); 0 if empty.
inline double median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

}  // namespace phongcl
