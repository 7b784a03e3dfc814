// The stress suite on a device without double precision (ctest runs this program with
// tests/no_fp64_shim.cpp preloaded, which hides cl_khr_fp64): precise and fast must keep
// their bounds without fp64, measured against the independent C++ double model
// (tests/reference_model.hpp), since mode reference needs fp64.
#include <gtest/gtest.h>

#include <cstdio>
#include <phongcl/phongcl.hpp>
#include <phongcl/testing/stress.hpp>

#include "reference_model.hpp"
#include "stress_checks.hpp"

namespace phongcl::testing {
namespace {

Context& context() {
  static Context instance;
  return instance;
}

TEST(WithoutFp64, TheDeviceHasNoDoublePrecision) {
  // Else the shim did not take, and every case below would test the fp64 path instead.
  ASSERT_FALSE(context().device().has_fp64) << "run with no_fp64_shim preloaded (ctest does)";
  EXPECT_THROW(context().shade(stress_suite().front().gbuffer, stress_suite().front().scene,
                               Mode::reference),
               Error);
}

class WithoutFp64Stress : public ::testing::TestWithParam<std::size_t> {};

TEST_P(WithoutFp64Stress, PreciseAndFastKeepTheirBoundsAgainstTheDoubleModel) {
  ASSERT_FALSE(context().device().has_fp64);
  const StressCase& c = stress_suite()[GetParam()];
  SCOPED_TRACE(c.family + ": " + c.name);
  const std::vector<ErrorStats> errors =
      expect_stress_bounds(context(), c, reference_shade(c.gbuffer, c.scene));
  // The rows of docs/model.md's stress table without fp64.
  for (std::size_t m = 0; m < errors.size(); ++m) {
    std::printf("without fp64 | %s | %s | %s | %.3g | %.3g | %s\n", c.family.c_str(),
                c.name.c_str(), m == 0 ? "precise" : "fast", errors[m].max_relative,
                errors[m].mean_relative, c.bounded ? "bounded" : "reported");
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, WithoutFp64Stress,
                         ::testing::Range(std::size_t{0}, stress_suite().size()), stress_test_name);

}  // namespace
}  // namespace phongcl::testing
