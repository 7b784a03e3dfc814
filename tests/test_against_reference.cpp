// Every mode against the C++ double-precision model on random G-buffers and scenes
// with several materials (docs/model.md, accuracy bounds).
#include "reference_model.hpp"
#include "test_helpers.hpp"

namespace phongcl::testing {
namespace {

class AgainstReference : public ::testing::TestWithParam<Mode> {};

TEST_P(AgainstReference, RandomScenesWithSeveralMaterialsMeetTheBound) {
  // 37 x 23 is no multiple of the vector width: the padded tail is exercised too.
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const Scene scene = random_scene(40, seed);
    const GBuffer gbuffer = random_gbuffer(37, 23, int(scene.materials.size()), seed);
    const Image truth = reference_shade(gbuffer, scene);
    const Image image = shared_context().shade(gbuffer, scene, GetParam());
    const ErrorStats error = compare_images(image, truth);
    EXPECT_LE(error.max_relative, relative_bound(GetParam()))
        << "seed " << seed << ", worst pixel " << error.worst_pixel << " " << error.worst_channel;
    EXPECT_EQ(error.non_finite, 0u);
  }
}

TEST_P(AgainstReference, AovPartsMatchTheModelAndSumToTheColour) {
  const Scene scene = random_scene(16, 7);
  const GBuffer gbuffer = random_gbuffer(20, 20, int(scene.materials.size()), 7);
  ShadeOptions options;
  options.mode = GetParam();
  options.aov = true;
  const Image image = shared_context().shade(gbuffer, scene, options);
  const Image truth = reference_shade(gbuffer, scene, true);
  // The colour keeps the mode's bound, and so does each part measured against the
  // colour it is part of: a part on its own can be far smaller than the colour (a
  // grazing diffuse term, a weak lobe skipped below the ambient floor).
  Image colour = image, colour_truth = truth;
  for (Image* keep : {&colour, &colour_truth}) {
    keep->channels.resize(3);
    keep->planes.resize(3 * keep->pixel_count());
  }
  EXPECT_LE(compare_images(colour, colour_truth).max_relative, relative_bound(GetParam()));
  double largest = 0;
  for (std::size_t i = 0; i < 3 * truth.pixel_count(); ++i) {
    largest = std::max(largest, double(truth.planes[i]));
  }
  for (std::size_t part = 3; part < 12; ++part) {
    for (std::size_t i = 0; i < image.pixel_count(); ++i) {
      const double denominator = std::max(double(truth.plane(part % 3)[i]), 1e-6 * largest);
      EXPECT_LE(
          std::fabs(double(image.plane(part)[i]) - double(truth.plane(part)[i])) / denominator,
          relative_bound(GetParam()))
          << image.channels[part] << " pixel " << i;
    }
  }
  for (std::size_t i = 0; i < image.pixel_count(); ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      const float sum = image.plane(3 + c)[i] + image.plane(6 + c)[i] + image.plane(9 + c)[i];
      if (sum == 0) continue;  // background
      EXPECT_NEAR(image.plane(c)[i], sum, 1e-6f * std::max(1.0f, sum));
    }
  }
}

TEST_P(AgainstReference, DemoSceneMeetsTheBound) {
  const SceneAndGBuffer demo = make_demo(240, 112);
  const ErrorStats error =
      compare_images(shared_context().shade(demo.gbuffer, demo.scene, GetParam()),
                     reference_shade(demo.gbuffer, demo.scene));
  EXPECT_LE(error.max_relative, relative_bound(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(AllModes, AgainstReference, ::testing::ValuesIn(kAllModes),
                         mode_test_name);

TEST(AgainstReference, ManyLightsAccumulateWithinThePreciseBound) {
  const Scene scene = random_scene(4096, 11);
  const GBuffer gbuffer = random_gbuffer(16, 8, int(scene.materials.size()), 11);
  const ErrorStats error = compare_images(shared_context().shade(gbuffer, scene, Mode::precise),
                                          reference_shade(gbuffer, scene));
  EXPECT_LE(error.max_relative, relative_bound(Mode::precise));
}

}  // namespace
}  // namespace phongcl::testing
