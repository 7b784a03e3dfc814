// Configurations whose answer is known in closed form (docs/model.md).
#include <cmath>

#include "reference_model.hpp"
#include "test_helpers.hpp"

namespace phongcl::testing {
namespace {

const Rgb kAmbient{0.1f, 0.2f, 0.05f};
const Rgb kDiffuse{0.5f, 0.25f, 0.7f};
const Rgb kSpecular{0.3f, 0.6f, 0.2f};
const Rgb kIntensity{0.5f, 1.0f, 2.0f};

Scene scene_with(Vec3 observer, Vec3 light_position, float shininess, float range = 0) {
  Scene scene;
  scene.observer = observer;
  scene.materials = {material(kAmbient, kDiffuse, kSpecular, shininess)};
  scene.lights = {{light_position, kIntensity, range}};
  return scene;
}

// I = (ka + kd * diffuse + ks * specular) * I_m for the one light.
std::array<double, 3> expected(double diffuse, double specular) {
  std::array<double, 3> rgb{};
  for (int c = 0; c < 3; ++c) {
    rgb[c] =
        (double(kAmbient[c]) + double(kDiffuse[c]) * diffuse + double(kSpecular[c]) * specular) *
        kIntensity[c];
  }
  return rgb;
}

class ClosedForm : public ::testing::TestWithParam<Mode> {};

TEST_P(ClosedForm, LightAlongNormalAndViewGivesAllThreeTerms) {
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  for (float shininess : {1.0f, 24.5f, 32.0f, 1000.0f}) {
    expect_rgb_near(shade_one(pixel, scene_with({0, 0, 5}, {0, 0, 3}, shininess), GetParam()),
                    expected(1, 1), GetParam());
  }
}

TEST_P(ClosedForm, LightBehindTheSurfaceGivesAmbientOnly) {
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  expect_rgb_near(shade_one(pixel, scene_with({0, 0, 5}, {0.5f, 0, -3}, 16), GetParam()),
                  expected(0, 0), GetParam());
}

TEST_P(ClosedForm, LightInTheTangentPlaneGivesAmbientOnly) {
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  expect_rgb_near(shade_one(pixel, scene_with({0, 0, 5}, {3, 0, 0}, 16), GetParam()),
                  expected(0, 0), GetParam());
}

TEST_P(ClosedForm, GrazingLightGivesItsCosine) {
  // Light at elevation asin(0.01) over the tangent plane: cos(theta_n) = 0.01. The
  // observer looks straight down the normal, so cos(theta_r) = 0.02 and specular
  // (0.02^64) is negligible.
  const double cosine = 0.01;
  const double distance = 4;
  const Vec3 light{float(distance * std::sqrt(1 - cosine * cosine)), 0, float(distance * cosine)};
  const Scene scene = scene_with({0, 0, 5}, light, 64);
  const double actual_cosine = double(light[2]) / std::hypot(double(light[0]), double(light[2]));
  expect_rgb_near(shade_one(one_pixel({0, 0, 0}, {0, 0, 1}), scene, GetParam()),
                  expected(actual_cosine, 0), GetParam());
}

TEST_P(ClosedForm, GrazingLightOnADiffuseOnlySurfaceGivesItsCosine) {
  // ka = ks = 0: the grazing diffuse term is the whole pixel, so its cosine must be right
  // to the mode's bound relative to itself. The normal is no axis, so the plain dot
  // product of rounded unit vectors is off by a few 1e-8 absolute: 1e-3 relative at 1e-5.
  const double n[3] = {0.3, -0.4, 0.866};
  const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  const double tangent[3] = {0.8, 0.6, 0};  // n . tangent = 0
  for (double cosine : {1e-5, 1e-3, 3e-2}) {
    Vec3 light;
    for (int axis = 0; axis < 3; ++axis) {
      light[axis] =
          float(4 * (std::sqrt(1 - cosine * cosine) * tangent[axis] + cosine * n[axis] / length));
    }
    Scene scene = scene_with({0.3f, 0.2f, 5}, light, 64);
    scene.materials = {material({0, 0, 0}, kDiffuse, {0, 0, 0}, 64)};
    // The cosine of the light as stored in float, in double.
    double dot = 0, light_squared = 0;
    for (int axis = 0; axis < 3; ++axis) {
      dot += double(float(n[axis])) * double(light[axis]);
      light_squared += double(light[axis]) * double(light[axis]);
    }
    const double stored_length =
        std::sqrt(double(float(n[0])) * float(n[0]) + double(float(n[1])) * float(n[1]) +
                  double(float(n[2])) * float(n[2]));
    const double actual_cosine = dot / (stored_length * std::sqrt(light_squared));
    std::array<double, 3> rgb{};
    for (int c = 0; c < 3; ++c) rgb[c] = double(kDiffuse[c]) * actual_cosine * kIntensity[c];
    SCOPED_TRACE(cosine);
    const GBuffer pixel = one_pixel({0, 0, 0}, {float(n[0]), float(n[1]), float(n[2])});
    expect_rgb_near(shade_one(pixel, scene, GetParam()), rgb, GetParam());
  }
}

TEST_P(ClosedForm, AmbientIsKaTimesTheSumOfLightsOfDifferentIntensities) {
  // Three lights of different intensities and colours, one behind the surface: the
  // ambient part is ka times their sum (not their mean, nor the strongest), whatever
  // their geometry.
  Scene scene;
  scene.observer = {0, 0, 5};
  scene.materials = {material(kAmbient, {0, 0, 0}, {0, 0, 0}, 8)};
  scene.lights = {
      {{0, 0, 3}, {0.5f, 1, 2}, 0}, {{2, 1, 4}, {3, 0.25f, 0}, 0}, {{0, 0, -3}, {7, 5, 0.5f}, 0}};
  std::array<double, 3> rgb{};
  for (int c = 0; c < 3; ++c) {
    double total = 0;
    for (const Light& light : scene.lights) total += light.intensity[c];
    rgb[c] = double(kAmbient[c]) * total;
  }
  expect_rgb_near(shade_one(one_pixel({0, 0, 0}, {0, 0, 1}), scene, GetParam()), rgb, GetParam());
}

TEST_P(ClosedForm, ExactMirrorConfigurationGivesFullSpecular) {
  // Light and observer symmetric about the normal: k = v, so cos(theta_r) = 1 for every
  // shininess, and cos(theta_n) = cos(45 degrees).
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  for (float shininess : {0.5f, 24.5f, 1000.0f}) {
    const Scene scene = scene_with({-2, 0, 2}, {3, 0, 3}, shininess);
    expect_rgb_near(shade_one(pixel, scene, GetParam()), expected(std::sqrt(0.5), 1), GetParam());
  }
}

TEST_P(ClosedForm, ShininessZeroIsThePseudoLambertianLobe) {
  // Observer on the far side of the mirror direction: cos(theta_r) < 0, yet alpha = 0
  // gives specular 1 wherever the light is in front.
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  const Scene scene = scene_with({3, 0, 0.1f}, {3, 0, 3}, 0);
  expect_rgb_near(shade_one(pixel, scene, GetParam()), expected(std::sqrt(0.5), 1), GetParam());
}

TEST_P(ClosedForm, SpecularFollowsThePowerOfTheReflectionCosine) {
  // Observer at 30 degrees from the mirror direction in the plane of incidence.
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  const double mirror = 3.14159265358979 / 4, off = 3.14159265358979 / 6;
  const Vec3 observer{float(-5 * std::sin(mirror - off)), 0, float(5 * std::cos(mirror - off))};
  const double cr = std::cos(off);
  for (float shininess : {1.0f, 7.25f, 32.0f}) {
    const Scene scene = scene_with(observer, {2, 0, 2}, shininess);
    // The float observer position moves the true angle slightly: take it from the floats.
    const double ox = observer[0], oz = observer[2];
    const double exact_cr = (-ox * std::sqrt(0.5) + oz * std::sqrt(0.5)) / std::hypot(ox, oz);
    ASSERT_NEAR(exact_cr, cr, 1e-6);
    expect_rgb_near(shade_one(pixel, scene, GetParam()),
                    expected(std::sqrt(0.5), std::pow(exact_cr, double(shininess))), GetParam());
  }
}

TEST_P(ClosedForm, AmbientScalesWithTotalIntensityAndTermsAdd) {
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  Scene scene = scene_with({0, 0, 5}, {0, 0, 3}, 8);
  scene.lights.push_back({{0, 0, -3}, kIntensity, 0});  // behind: ambient only
  std::array<double, 3> rgb = expected(1, 1);
  for (int c = 0; c < 3; ++c) rgb[c] += double(kAmbient[c]) * kIntensity[c];
  expect_rgb_near(shade_one(pixel, scene, GetParam()), rgb, GetParam());
}

TEST_P(ClosedForm, RangedLightFadesAsOneMinusDistanceToTheFourthSquared) {
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  const float range = 4;
  for (float distance : {1.0f, 2.0f, 3.5f}) {
    const double q = double(distance) / range;
    const double w = (1 - q * q * q * q) * (1 - q * q * q * q);
    expect_rgb_near(
        shade_one(pixel, scene_with({0, 0, 5}, {0, 0, distance}, 16, range), GetParam()),
        expected(w, w), GetParam());
  }
  // Beyond the range only the (global) ambient part remains.
  expect_rgb_near(shade_one(pixel, scene_with({0, 0, 5}, {0, 0, 4.5f}, 16, range), GetParam()),
                  expected(0, 0), GetParam());
}

TEST_P(ClosedForm, NormalLengthDoesNotMatter) {
  // Held against the C++ double model first, so the self-consistency below cannot pass
  // on a pixel that is wrong at every length.
  const Scene scene = scene_with({0, 0, 5}, {1, 1, 3}, 24.5f);
  const GBuffer unit_pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  const Rgb unit = shade_one(unit_pixel, scene, GetParam());
  const Image truth = reference_shade(unit_pixel, scene);
  expect_rgb_near(unit, {truth.plane(0)[0], truth.plane(1)[0], truth.plane(2)[0]}, GetParam());
  for (float length : {1e-20f, 1e-3f, 7.0f, 1e20f}) {
    const Rgb scaled = shade_one(one_pixel({0, 0, 0}, {0, 0, length}), scene, GetParam());
    expect_rgb_near(scaled, {unit[0], unit[1], unit[2]}, GetParam());
  }
}

INSTANTIATE_TEST_SUITE_P(AllModes, ClosedForm, ::testing::ValuesIn(kAllModes), mode_test_name);

}  // namespace
}  // namespace phongcl::testing
