// What the two stress test programs share: the cases, their test names, and the check of
// precise and fast against a truth image.
#pragma once

#include <gtest/gtest.h>

#include <cctype>
#include <phongcl/phongcl.hpp>
#include <phongcl/testing/stress.hpp>
#include <string>
#include <vector>

namespace phongcl::testing {

inline const std::vector<StressCase>& stress_suite() {
  static const std::vector<StressCase> all = stress_cases();
  return all;
}

// "grazing_26": the case's family and index, as a test name.
inline std::string stress_test_name(const ::testing::TestParamInfo<std::size_t>& param_info) {
  std::string name =
      stress_suite()[param_info.param].family + "_" + std::to_string(param_info.param);
  for (char& ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  return name;
}

// Shades the case in precise and fast, expects no non-finite value and, for a bounded
// case, each mode's bound against `truth`; returns the errors, precise first.
inline std::vector<ErrorStats> expect_stress_bounds(Context& context, const StressCase& c,
                                                    const Image& truth) {
  std::vector<ErrorStats> errors;
  for (Mode mode : {Mode::precise, Mode::fast}) {
    const ErrorStats error = compare_images(context.shade(c.gbuffer, c.scene, mode), truth);
    EXPECT_EQ(error.non_finite, 0u) << to_string(mode);
    if (c.bounded) {
      EXPECT_LE(error.max_relative, mode_error_bound(mode))
          << to_string(mode) << " worst pixel " << error.worst_pixel << " " << error.worst_channel;
    }
    errors.push_back(error);
  }
  return errors;
}

}  // namespace phongcl::testing
