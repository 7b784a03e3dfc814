#pragma once

#include <cstddef>
#include <phongcl/export.hpp>
#include <phongcl/types.hpp>
#include <string>

namespace phongcl {

// Error of an image against a reference image by the measure of docs/model.md, accuracy:
// relative error = |out - ref| / max(|ref|, 1e-6 * max(ref over the image)), taken over
// every channel the two images share (the floor uses the largest value of those).
struct ErrorStats {
  double max_relative = 0;
  double mean_relative = 0;
  double max_absolute = 0;
  double max_ulps = 0;  // |out - ref| in units in the last place of ref as a float
  std::size_t worst_pixel = 0;
  std::string worst_channel;
  std::size_t non_finite = 0;  // values of `out` that are NaN or infinite where ref is finite
};

PHONGCL_API ErrorStats compare_images(const Image& out, const Image& reference);

// Each mode's bound on ErrorStats::max_relative against mode reference (docs/model.md,
// accuracy): 1e-5 for precise, 1e-3 for fast, 0 for reference itself.
PHONGCL_API double mode_error_bound(Mode mode);

// One unit in the last place of x as a float (the gap to the next float away from zero).
PHONGCL_API double float_ulp(double x);

}  // namespace phongcl
