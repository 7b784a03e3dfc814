// The stress suite on a device without double precision (ctest runs this program with
// tests/no_fp64_shim.cpp preloaded, which hides cl_khr_fp64): precise and fast must keep
// their bounds without fp64, measured against the independent C++ double model
// (tests/reference_model.hpp), since mode reference needs fp64.
#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <phongcl/phongcl.hpp>
#include <phongcl/stress.hpp>

#include "reference_model.hpp"

namespace phongcl::testing {
namespace {

Context& context() {
  static Context instance;
  return instance;
}

const std::vector<StressCase>& cases() {
  static const std::vector<StressCase> all = stress_cases();
  return all;
}

TEST(WithoutFp64, TheDeviceHasNoDoublePrecision) {
  // Else the shim did not take, and every case below would test the fp64 path instead.
  ASSERT_FALSE(context().device().has_fp64) << "run with no_fp64_shim preloaded (ctest does)";
  EXPECT_THROW(context().shade(cases().front().gbuffer, cases().front().scene, Mode::reference),
               Error);
}

class WithoutFp64Stress : public ::testing::TestWithParam<std::size_t> {};

TEST_P(WithoutFp64Stress, PreciseAndFastKeepTheirBoundsAgainstTheDoubleModel) {
  ASSERT_FALSE(context().device().has_fp64);
  const StressCase& c = cases()[GetParam()];
  SCOPED_TRACE(c.family + ": " + c.name);
  const Image truth = reference_shade(c.gbuffer, c.scene);
  for (Mode mode : {Mode::precise, Mode::fast}) {
    const ErrorStats error = compare_images(context().shade(c.gbuffer, c.scene, mode), truth);
    // The row of docs/model.md's stress table without fp64.
    std::printf("without fp64 | %s | %s | %s | %.3g | %.3g | %s\n", c.family.c_str(),
                c.name.c_str(), to_string(mode), error.max_relative, error.mean_relative,
                c.bounded ? "bounded" : "reported");
    EXPECT_EQ(error.non_finite, 0u) << to_string(mode);
    if (c.bounded) {
      EXPECT_LE(error.max_relative, mode_error_bound(mode))
          << to_string(mode) << " worst pixel " << error.worst_pixel << " " << error.worst_channel;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, WithoutFp64Stress, ::testing::Range(std::size_t{0}, cases().size()),
                         [](const ::testing::TestParamInfo<std::size_t>& param_info) {
                           std::string name = cases()[param_info.param].family + "_" +
                                              std::to_string(param_info.param);
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace phongcl::testing
