// The degenerate cases of docs/model.md: defined results, never NaN.
#include <cmath>
#include <limits>

#include "reference_model.hpp"
#include "test_helpers.hpp"

namespace phongcl::testing {
namespace {

const Rgb kBackground{0.25f, 0.5f, 0.75f};

Scene basic_scene(Vec3 observer, Vec3 light, float shininess) {
  Scene scene;
  scene.observer = observer;
  scene.background = kBackground;
  scene.materials = {
      material({0.1f, 0.1f, 0.1f}, {0.5f, 0.5f, 0.5f}, {0.4f, 0.4f, 0.4f}, shininess)};
  scene.lights = {{light, {1, 2, 3}, 0}};
  return scene;
}

class Degenerate : public ::testing::TestWithParam<Mode> {};

TEST_P(Degenerate, LightExactlyAtTheSurfacePointAddsAmbientOnly) {
  const Scene scene = basic_scene({0, 0, 5}, {1.5f, -2, 0.25f}, 16);
  const Rgb rgb = shade_one(one_pixel({1.5f, -2, 0.25f}, {0, 0, 1}), scene, GetParam());
  expect_rgb_near(rgb, {0.1, 0.2, 0.3}, GetParam());
}

TEST_P(Degenerate, ObserverExactlyAtTheSurfacePointHasNoSpecular) {
  const Scene scene = basic_scene({0, 0, 0}, {0, 0, 2}, 16);
  expect_rgb_near(shade_one(one_pixel({0, 0, 0}, {0, 0, 1}), scene, GetParam()), {0.6, 1.2, 1.8},
                  GetParam());
  // With shininess 0 the lobe does not depend on the observer: specular stays 1.
  const Scene lambertian = basic_scene({0, 0, 0}, {0, 0, 2}, 0);
  expect_rgb_near(shade_one(one_pixel({0, 0, 0}, {0, 0, 1}), lambertian, GetParam()),
                  {1.0, 2.0, 3.0}, GetParam());
}

TEST_P(Degenerate, PixelsWithoutGeometryGetTheBackground) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  GBuffer gbuffer(7, 1);
  gbuffer.set_pixel(0, {nan, 0, 0}, {0, 0, 1});
  gbuffer.set_pixel(1, {0, inf, 0}, {0, 0, 1});
  gbuffer.set_pixel(2, {0, 0, 0}, {0, -inf, 1});
  gbuffer.set_pixel(3, {0, 0, 0}, {0, 0, nan});
  gbuffer.set_pixel(4, {0, 0, 0}, {0, 0, 0});      // zero normal (Blender's background)
  gbuffer.set_pixel(5, {0, 0, 0}, {0, 0, 1}, -1);  // negative material index
  gbuffer.set_pixel(6, {0, 0, 0}, {0, 0, 1}, 0);   // a real surface, for contrast
  const Scene scene = basic_scene({0, 0, 5}, {0, 0, 2}, 16);
  Image image = shared_context().shade(gbuffer, scene, GetParam());
  for (std::size_t i = 0; i < 6; ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      EXPECT_EQ(image.plane(c)[i], kBackground[c]) << "pixel " << i << " channel " << c;
    }
  }
  expect_rgb_near({image.plane(0)[6], image.plane(1)[6], image.plane(2)[6]}, {1.0, 2.0, 3.0},
                  GetParam());
}

TEST_P(Degenerate, BackgroundPixelsHaveZeroAovs) {
  GBuffer gbuffer(2, 1);
  gbuffer.set_pixel(1, {0, 0, 0}, {0, 0, 1});
  ShadeOptions options;
  options.mode = GetParam();
  options.aov = true;
  Image image = shared_context().shade(gbuffer, basic_scene({0, 0, 5}, {0, 0, 2}, 16), options);
  ASSERT_EQ(image.channels.size(), 12u);
  for (std::size_t c = 3; c < 12; ++c) EXPECT_EQ(image.plane(c)[0], 0.0f);
  for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(image.plane(c)[0], kBackground[c]);
}

TEST_P(Degenerate, NoLightsGiveBlackSurfaces) {
  Scene scene = basic_scene({0, 0, 5}, {0, 0, 2}, 16);
  scene.lights.clear();
  expect_rgb_near(shade_one(one_pixel({0, 0, 0}, {0, 0, 1}), scene, GetParam()), {0, 0, 0},
                  GetParam());
}

TEST_P(Degenerate, ExtremeButFiniteGeometryGivesFiniteOutput) {
  for (float s : {1e-20f, 1e-12f, 1e12f, 1e20f, 1e25f}) {
    const Scene scene = basic_scene({0, 0, 5 * s}, {s, s, 2 * s}, 24.5f);
    const Rgb rgb = shade_one(one_pixel({0, 0, 0}, {0, 0, 1}), scene, GetParam());
    for (float value : rgb) EXPECT_TRUE(std::isfinite(value)) << "scale " << s;
    // Scaling the whole scene does not change any angle, so the colour is the same.
    const Scene unit = basic_scene({0, 0, 5}, {1, 1, 2}, 24.5f);
    const Rgb expected = shade_one(one_pixel({0, 0, 0}, {0, 0, 1}), unit, Mode::reference);
    expect_rgb_near(rgb, {expected[0], expected[1], expected[2]}, GetParam());
  }
}

TEST(DegenerateInput, MaterialIndexOutOfRangeNamesTheFirstPixel) {
  GBuffer gbuffer(4, 3);
  for (std::size_t i = 0; i < gbuffer.pixel_count(); ++i) {
    // Pixel 6 (x = 2, y = 1) is the first out of range; pixel 9 is too.
    gbuffer.set_pixel(i, {0, 0, 0}, {0, 0, 1}, i == 6 ? 3 : i == 9 ? 5 : 0);
  }
  const Scene scene = basic_scene({0, 0, 5}, {0, 0, 2}, 16);
  try {
    shared_context().shade(gbuffer, scene);
    FAIL() << "expected phongcl::Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("(2, 1)"), std::string::npos) << error.what();
  }
}

TEST(DegenerateInput, EmptyGBufferGivesEmptyImage) {
  const Image image = shared_context().shade(GBuffer(0, 0), basic_scene({0, 0, 5}, {0, 0, 2}, 16));
  EXPECT_EQ(image.pixel_count(), 0u);
  EXPECT_EQ(image.channels.size(), 3u);
  // The channels asked for are there even without pixels.
  ShadeOptions options;
  options.aov = true;
  options.light_count_aov = true;
  const Image parts =
      shared_context().shade(GBuffer(0, 0), basic_scene({0, 0, 5}, {0, 0, 2}, 16), options);
  EXPECT_EQ(parts.channels.size(), 13u);
  EXPECT_EQ(parts.channels.back(), "lightcount");
}

// Only a zero normal is background: one of subnormal components (about 1e-40, down to
// the smallest float) is normalized like any other, and so is a light direction.
TEST_P(Degenerate, SubnormalNormalsAndDirectionsAreNormalizedLikeAnyOther) {
  const float tiny = 1e-40f, smallest = std::numeric_limits<float>::denorm_min();
  ASSERT_LT(tiny, std::numeric_limits<float>::min());  // subnormal
  const Scene scene = basic_scene({0, 0, 5}, {3, 1, 2}, 16);
  const std::pair<Vec3, Vec3> normals[] = {{{0, 0, tiny}, {0, 0, 1}},
                                           {{tiny, 0, tiny}, {1, 0, 1}},
                                           {{-tiny, 2 * tiny, 3 * tiny}, {-1, 2, 3}},
                                           {{0, smallest, 0}, {0, 1, 0}}};
  for (const auto& [small, unit] : normals) {
    const Rgb expected = shade_one(one_pixel({0, 0, 0}, unit), scene, GetParam());
    const Rgb rgb = shade_one(one_pixel({0, 0, 0}, small), scene, GetParam());
    ASSERT_GT(expected[1], 0.2f);  // diffuse and specular, not ambient only
    expect_rgb_near(rgb, {expected[0], expected[1], expected[2]}, GetParam());
  }
  Scene directional = scene;
  directional.lights[0].type = LightType::directional;
  directional.lights[0].direction = {-tiny, 0, -tiny};
  const Rgb rgb = shade_one(one_pixel({0, 0, 0}, {0, 0, 1}), directional, GetParam());
  directional.lights[0].direction = {-1, 0, -1};
  const Rgb expected = shade_one(one_pixel({0, 0, 0}, {0, 0, 1}), directional, GetParam());
  ASSERT_GT(expected[1], 0.2f);
  expect_rgb_near(rgb, {expected[0], expected[1], expected[2]}, GetParam());
}

INSTANTIATE_TEST_SUITE_P(AllModes, Degenerate, ::testing::ValuesIn(kAllModes), mode_test_name);

}  // namespace
}  // namespace phongcl::testing
