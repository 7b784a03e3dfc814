// The benchmarks' statistics (bench/, `phongcl bench`): the tuner's median
// (phongcl/detail/measure.hpp), so that a benchmark and tune_device report the same number.
#pragma once

#include <phongcl/detail/measure.hpp>

namespace phongcl {

using detail::median;

}  // namespace phongcl
