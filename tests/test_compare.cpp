// The error measure itself (compare_images): images with planted errors give exactly the
// figures the measure defines, so an accuracy test cannot pass because the measure is wrong.
#include <cmath>
#include <limits>

#include "test_helpers.hpp"

namespace phongcl::testing {
namespace {

// A 4 x 2 R, G, B image with every value 1 except the ones a test plants.
Image flat_image() {
  Image image;
  image.width = 4;
  image.height = 2;
  image.channels = {"R", "G", "B"};
  image.planes.assign(3 * 8, 1.0f);
  return image;
}

TEST(CompareImages, IdenticalImagesHaveNoError) {
  const ErrorStats stats = compare_images(flat_image(), flat_image());
  EXPECT_EQ(stats.max_relative, 0);
  EXPECT_EQ(stats.mean_relative, 0);
  EXPECT_EQ(stats.max_absolute, 0);
  EXPECT_EQ(stats.max_ulps, 0);
  EXPECT_EQ(stats.non_finite, 0u);
}

TEST(CompareImages, PlantedErrorsGiveTheirMaxMeanUlpsAndPlace) {
  Image reference = flat_image(), out = flat_image();
  reference.plane(1)[5] = 4;                      // G of pixel 5: the largest reference value
  out.plane(1)[5] = float(4 + 8 * float_ulp(4));  // 8 ulps of 4
  out.plane(2)[6] = 1.0f + 0.25f;                 // B of pixel 6: 25 % off, the worst
  const ErrorStats stats = compare_images(out, reference);
  EXPECT_DOUBLE_EQ(stats.max_relative, 0.25);
  EXPECT_EQ(stats.worst_pixel, 6u);
  EXPECT_EQ(stats.worst_channel, "B");
  EXPECT_DOUBLE_EQ(stats.max_absolute, 0.25);
  const double g_relative = 8 * float_ulp(4) / 4;
  EXPECT_DOUBLE_EQ(stats.mean_relative, (0.25 + g_relative) / 24);
  EXPECT_DOUBLE_EQ(stats.max_ulps, 0.25 / float_ulp(1));
  EXPECT_EQ(stats.non_finite, 0u);
}

TEST(CompareImages, SmallReferenceValuesAreMeasuredAgainstTheImageFloor) {
  // Relative to max(|ref|, 1e-6 x the largest reference value): a zero reference value
  // with an output of 1e-7 is 0.1 off when the largest value is 1.
  Image reference = flat_image(), out = flat_image();
  reference.plane(0)[2] = 0;
  out.plane(0)[2] = 1e-7f;
  const ErrorStats stats = compare_images(out, reference);
  EXPECT_NEAR(stats.max_relative, double(1e-7f) / 1e-6, 1e-12);
  EXPECT_EQ(stats.worst_pixel, 2u);
  EXPECT_EQ(stats.worst_channel, "R");
}

TEST(CompareImages, NonFiniteOutputsAreCountedAndInfinitelyWrong) {
  Image reference = flat_image(), out = flat_image();
  out.plane(0)[1] = std::numeric_limits<float>::quiet_NaN();
  out.plane(2)[7] = std::numeric_limits<float>::infinity();
  const ErrorStats stats = compare_images(out, reference);
  EXPECT_EQ(stats.non_finite, 2u);
  EXPECT_TRUE(std::isinf(stats.max_relative));
  EXPECT_EQ(stats.worst_pixel, 1u);  // the first of the two
}

TEST(CompareImages, OnlySharedChannelsCountAndSizesMustMatch) {
  Image reference = flat_image(), out = flat_image();
  out.channels = {"R", "G", "lightcount"};
  out.plane(2)[0] = 99;  // not in the reference: ignored
  EXPECT_EQ(compare_images(out, reference).max_relative, 0);
  Image smaller = flat_image();
  smaller.width = 2;
  smaller.planes.resize(3 * 4);
  EXPECT_THROW(compare_images(smaller, reference), Error);
}

}  // namespace
}  // namespace phongcl::testing
