#include <algorithm>
#include <cmath>
#include <limits>
#include <phongcl/compare.hpp>
#include <phongcl/error.hpp>
#include <vector>

#include "accuracy.h"

namespace phongcl {

double mode_error_bound(Mode mode) {
  switch (mode) {
    case Mode::reference:
      return 0;
    case Mode::precise:
      return PHONGCL_PRECISE_BOUND;
    case Mode::fast:
      return PHONGCL_FAST_BOUND;
  }
  return 0;
}

// The kernel's shares of each bound (accuracy.h) leave room for the rest of its error.
static_assert(PHONGCL_PRECISE_LOBE_FLOOR + PHONGCL_PRECISE_CONE_BUDGET +
                  PHONGCL_PRECISE_LOBE_BUDGET + PHONGCL_CHAIN_SHARE(PHONGCL_PRECISE_LONGEST_CHAIN) <
              PHONGCL_PRECISE_BOUND / 2);
static_assert(PHONGCL_FAST_LOBE_FLOOR + PHONGCL_FAST_CONE_BUDGET +
                  PHONGCL_CHAIN_SHARE(PHONGCL_FAST_LONGEST_CHAIN) <
              PHONGCL_FAST_BOUND / 2);

double float_ulp(double x) {
  const float magnitude = std::fabs(static_cast<float>(x));
  if (!std::isfinite(magnitude)) return std::numeric_limits<double>::infinity();
  const float next = std::nextafter(magnitude, std::numeric_limits<float>::infinity());
  if (std::isinf(next)) return double(magnitude) - double(std::nextafter(magnitude, 0.0f));
  return double(next) - double(magnitude);
}

ErrorStats compare_images(const Image& out, const Image& reference) {
  if (out.width != reference.width || out.height != reference.height) {
    throw Error("compare: images differ in size");
  }
  // Channels present in both, as (out index, reference index).
  std::vector<std::pair<std::size_t, std::size_t>> shared;
  for (std::size_t c = 0; c < out.channels.size(); ++c) {
    auto found = std::find(reference.channels.begin(), reference.channels.end(), out.channels[c]);
    if (found != reference.channels.end()) {
      shared.emplace_back(c, std::size_t(found - reference.channels.begin()));
    }
  }
  if (shared.empty()) throw Error("compare: images share no channel");

  const std::size_t count = out.pixel_count();
  double largest = 0;
  for (const auto& [unused, r] : shared) {
    const float* ref = reference.plane(r);
    for (std::size_t i = 0; i < count; ++i) {
      if (std::isfinite(ref[i])) largest = std::max(largest, std::fabs(double(ref[i])));
    }
  }
  const double floor = PHONGCL_ERROR_FLOOR * largest;

  ErrorStats stats;
  double relative_sum = 0;
  for (const auto& [o, r] : shared) {
    const float* value = out.plane(o);
    const float* ref = reference.plane(r);
    for (std::size_t i = 0; i < count; ++i) {
      double absolute, relative, ulps;
      if (!std::isfinite(value[i]) && std::isfinite(ref[i])) ++stats.non_finite;
      if (value[i] == ref[i]) {  // also equal infinities and overflow agreeing
        absolute = relative = ulps = 0;
      } else {
        absolute = std::fabs(double(value[i]) - double(ref[i]));
        const double denominator = std::max(std::fabs(double(ref[i])), floor);
        relative =
            denominator > 0 ? absolute / denominator : std::numeric_limits<double>::infinity();
        ulps = absolute / float_ulp(ref[i]);
        if (std::isnan(absolute))
          absolute = relative = ulps = std::numeric_limits<double>::infinity();
      }
      relative_sum += relative;
      stats.max_absolute = std::max(stats.max_absolute, absolute);
      stats.max_ulps = std::max(stats.max_ulps, ulps);
      if (relative > stats.max_relative || (relative > 0 && stats.worst_channel.empty())) {
        stats.max_relative = relative;
        stats.worst_pixel = i;
        stats.worst_channel = out.channels[o];
      }
    }
  }
  if (count > 0) stats.mean_relative = relative_sum / double(count * shared.size());
  return stats;
}

}  // namespace phongcl
