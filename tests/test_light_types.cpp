// Directional and spot lights, attenuation and colour passes (docs/model.md): closed
// forms, every mode against the C++ double model, culling that changes nothing, and the
// input errors of the scene format.
#include <cmath>

#include "reference_model.hpp"
#include "test_helpers.hpp"

namespace phongcl::testing {
namespace {

const Rgb kAmbient{0.1f, 0.2f, 0.05f};
const Rgb kDiffuse{0.5f, 0.25f, 0.7f};
const Rgb kSpecular{0.3f, 0.6f, 0.2f};
const Rgb kIntensity{0.5f, 1.0f, 2.0f};
constexpr double kPi = 3.14159265358979323846;

Scene one_light_scene(const Light& light, float shininess = 16, Vec3 observer = {0, 0, 5}) {
  Scene scene;
  scene.observer = observer;
  scene.materials = {material(kAmbient, kDiffuse, kSpecular, shininess)};
  scene.lights = {light};
  return scene;
}

Light directional(Vec3 direction) {
  Light light;
  light.type = LightType::directional;
  light.direction = direction;
  light.intensity = kIntensity;
  return light;
}

Light spot(Vec3 position, Vec3 direction, float inner, float outer) {
  Light light;
  light.type = LightType::spot;
  light.position = position;
  light.direction = direction;
  light.inner_cone_angle = inner;
  light.outer_cone_angle = outer;
  light.intensity = kIntensity;
  return light;
}

// (ka + (kd diffuse + ks specular) factor) I for the one light.
std::array<double, 3> expected(double diffuse, double specular, double factor = 1) {
  std::array<double, 3> rgb{};
  for (int c = 0; c < 3; ++c) {
    rgb[c] = (double(kAmbient[c]) +
              (double(kDiffuse[c]) * diffuse + double(kSpecular[c]) * specular) * factor) *
             kIntensity[c];
  }
  return rgb;
}

class LightTypes : public ::testing::TestWithParam<Mode> {};

TEST_P(LightTypes, DirectionalLightHeadOnGivesAllThreeTerms) {
  const GBuffer pixel = one_pixel({3, -2, 7}, {0, 0, 2});  // anywhere: no position
  Scene scene = one_light_scene(directional({0, 0, -4}), 32, {3, -2, 12});
  expect_rgb_near(shade_one(pixel, scene, GetParam()), expected(1, 1), GetParam());
}

TEST_P(LightTypes, DirectionalLightGivesTheSameCosineEverywhere) {
  // Travelling along (-1, 0, -1): cos(theta_n) = 1/sqrt(2) on a floor facing +z, at any
  // distance from the origin.
  GBuffer floor(3, 1);
  floor.set_pixel(0, {0, 0, 0}, {0, 0, 1});
  floor.set_pixel(1, {1e4f, -3e3f, 0}, {0, 0, 1});
  floor.set_pixel(2, {-0.5f, 0.25f, 0}, {0, 0, 1});
  const Scene scene = one_light_scene(directional({-1, 0, -1}), 16, {0, 0, 1e30f});
  const Image image = shared_context().shade(floor, scene, GetParam());
  for (std::size_t i = 0; i < 3; ++i) {
    // The observer is far above: k . v = cos(45 deg) again, and its 16th power tiny.
    const double lobe = std::pow(std::sqrt(0.5), 16);
    for (int c = 0; c < 3; ++c) {
      const double want = expected(std::sqrt(0.5), lobe)[std::size_t(c)];
      EXPECT_NEAR(image.plane(std::size_t(c))[i], want, relative_bound(GetParam()) * want)
          << "pixel " << i << " channel " << c;
    }
  }
}

TEST_P(LightTypes, DirectionalLightInTheTangentPlaneOrBehindGivesAmbientOnly) {
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  for (Vec3 direction : {Vec3{1, 0, 0}, Vec3{0, -3, 0}, Vec3{0.5f, 0, 1}}) {
    expect_rgb_near(shade_one(pixel, one_light_scene(directional(direction)), GetParam()),
                    expected(0, 0), GetParam());
  }
}

TEST_P(LightTypes, SpotLightOnItsAxisShadesLikeAPointLight) {
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  const Scene scene = one_light_scene(spot({0, 0, 3}, {0, 0, -1}, 0.1f, 0.5f), 24.5f);
  expect_rgb_near(shade_one(pixel, scene, GetParam()), expected(1, 1), GetParam());
}

TEST_P(LightTypes, SpotConeGivesTheSmoothstepOfTheSpecification) {
  // Pixel at 0.3 rad off the axis, between inner 0.2 and outer 0.4: cd = cos 0.3.
  const double angle = 0.3, inner = 0.2, outer = 0.4;
  const float x = float(3 * std::tan(angle));
  const GBuffer pixel = one_pixel({x, 0, 0}, {0, 0, 1});
  const Scene scene =
      one_light_scene(spot({0, 0, 3}, {0, 0, -1}, float(inner), float(outer)), 1, {x, 0, 5});
  const double t = (std::cos(angle) - std::cos(outer)) / (std::cos(inner) - std::cos(outer));
  // l and k . v: the light seen from the pixel along (-x, 0, 3).
  const double cn = 3 / std::hypot(double(x), 3.0);
  const double lobe = cn;  // v = n: k . v = 2 cn (n . v) - l . v = cn, to the power 1
  const Rgb shaded = shade_one(pixel, scene, GetParam());
  expect_rgb_near(shaded, expected(cn, lobe, t * t), GetParam());
}

TEST_P(LightTypes, OutsideTheOuterConeOnlyAmbientRemains) {
  const GBuffer pixel = one_pixel({3, 0, 0}, {0, 0, 1});  // 45 deg off the axis
  const Scene scene = one_light_scene(spot({0, 0, 3}, {0, 0, -1}, 0, 0.7f));
  expect_rgb_near(shade_one(pixel, scene, GetParam()), expected(0, 0), GetParam());
}

TEST_P(LightTypes, InverseSquareAttenuation) {
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  Light light{{0, 0, 2}, kIntensity};
  light.attenuation = {0, 0, 1};  // 1 / d^2 = 1/4
  expect_rgb_near(shade_one(pixel, one_light_scene(light, 8), GetParam()), expected(1, 1, 0.25),
                  GetParam());
  light.attenuation = {0.5f, 0.25f, 0.125f};  // 1 / (0.5 + 0.5 + 0.5)
  expect_rgb_near(shade_one(pixel, one_light_scene(light, 8), GetParam()), expected(1, 1, 1 / 1.5),
                  GetParam());
}

// Every light type at once, several materials, against the C++ double model.
Scene mixed_scene(int light_count, std::uint32_t seed) {
  Scene scene = random_scene(light_count, seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1, 1), angle(0.05f, 1.2f), small(0, 0.5f);
  for (std::size_t m = 0; m < scene.lights.size(); ++m) {
    Light& light = scene.lights[m];
    switch (m % 4) {
      case 0:  // keeps the range random_scene gave it
        light.attenuation = {1, small(rng), small(rng)};
        break;
      case 1:
        light.type = LightType::directional;
        light.direction = {unit(rng), unit(rng), -1};
        light.range = 0;
        break;
      case 2: {
        light.type = LightType::spot;
        light.direction = {unit(rng) * 0.5f, unit(rng) * 0.5f, -1};
        const float outer = angle(rng);
        light.outer_cone_angle = outer;
        light.inner_cone_angle = outer * small(rng);
        if (m % 8 == 2) light.attenuation = {0, 0, 1};
        break;
      }
      default:
        break;
    }
  }
  return scene;
}

TEST_P(LightTypes, MixedScenesMeetTheBound) {
  for (std::uint32_t seed : {1u, 2u}) {
    const Scene scene = mixed_scene(40, seed);
    const GBuffer gbuffer = random_gbuffer(37, 23, int(scene.materials.size()), seed);
    const ErrorStats error = compare_images(shared_context().shade(gbuffer, scene, GetParam()),
                                            reference_shade(gbuffer, scene));
    EXPECT_LE(error.max_relative, relative_bound(GetParam()))
        << "seed " << seed << ", worst pixel " << error.worst_pixel;
    EXPECT_EQ(error.non_finite, 0u);
  }
}

TEST_P(LightTypes, ColourPassesMultiplyTheCoefficientsPerPixel) {
  Scene scene = mixed_scene(12, 5);
  GBuffer gbuffer = random_gbuffer(33, 17, int(scene.materials.size()), 5);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> colour(0, 2);
  for (const char* pass : {"DiffCol", "GlossCol", "Emit"}) {
    GBuffer::ColourPass& planes = gbuffer.colour_passes[pass];
    for (std::vector<float>* plane : {&planes.r, &planes.g, &planes.b}) {
      plane->resize(gbuffer.pixel_count());
      for (float& value : *plane) value = colour(rng);
    }
  }
  gbuffer.colour_passes["DiffCol"].g[40] = -1;  // background where a material reads it
  gbuffer.colour_passes["GlossCol"].b[41] = std::numeric_limits<float>::quiet_NaN();
  // Materials name different passes (composed planes) or none.
  scene.materials[0].diffuse_pass = "DiffCol";
  scene.materials[1].diffuse_pass = "DiffCol";
  scene.materials[1].specular_pass = "GlossCol";
  scene.materials[2].ambient_pass = "Emit";
  scene.materials[3].specular_pass = "DiffCol";
  const ErrorStats error = compare_images(shared_context().shade(gbuffer, scene, GetParam()),
                                          reference_shade(gbuffer, scene));
  EXPECT_LE(error.max_relative, relative_bound(GetParam())) << "worst pixel " << error.worst_pixel;

  // Every material naming the same pass: its planes are read as they are.
  for (Material& m : scene.materials) m.diffuse_pass = "DiffCol";
  const ErrorStats shared = compare_images(shared_context().shade(gbuffer, scene, GetParam()),
                                           reference_shade(gbuffer, scene));
  EXPECT_LE(shared.max_relative, relative_bound(GetParam()));
}

TEST_P(LightTypes, CullingChangesNothing) {
  // Spot lights pointing down at a floor, directional lights from above and below.
  const SceneAndGBuffer floor = make_synthetic({96, 64, 24, 3, 16, 20, 0});
  Scene scene = floor.scene;
  for (std::size_t m = 0; m < scene.lights.size(); ++m) {
    if (m % 3 == 0) {
      scene.lights[m].type = LightType::spot;
      scene.lights[m].direction = {0.2f, -1, 0.1f};
      scene.lights[m].outer_cone_angle = 0.3f;
      scene.lights[m].attenuation = {0.2f, 0, 0.3f};
    } else if (m % 3 == 1) {
      scene.lights[m].type = LightType::directional;
      scene.lights[m].direction = {0.3f, m % 2 ? -1.0f : 1.0f, 0};
    }
  }
  ShadeOptions options;
  options.mode = GetParam();
  ShadeStats culled, whole;
  options.culling = Culling::always;
  options.collect_stats = true;
  Image with_culling;
  culled = shared_context().shade(floor.gbuffer, scene, options, with_culling);
  options.culling = Culling::never;
  Image without;
  whole = shared_context().shade(floor.gbuffer, scene, options, without);
  EXPECT_LE(compare_images(with_culling, without).max_relative, relative_bound(GetParam()) / 4);
  EXPECT_LE(compare_images(with_culling, reference_shade(floor.gbuffer, scene)).max_relative,
            relative_bound(GetParam()));
  // The spots' cones and the directional lights from below are dropped from most tiles.
  EXPECT_LT(double(culled.pairs_evaluated), 0.75 * double(culled.pairs_total));
}

INSTANTIATE_TEST_SUITE_P(AllModes, LightTypes, ::testing::ValuesIn(kAllModes), mode_test_name);

TEST(LightTypes, SceneFilesRoundTrip) {
  Scene scene = mixed_scene(8, 4);
  scene.materials[0].diffuse_pass = "DiffCol";
  scene.materials[1].specular_pass = "GlossCol";
  const std::filesystem::path dir = fresh_temp_dir("light_types");
  save_scene(scene, (dir / "s.json").string());
  const Scene loaded = load_scene((dir / "s.json").string());
  ASSERT_EQ(loaded.lights.size(), scene.lights.size());
  for (std::size_t m = 0; m < scene.lights.size(); ++m) {
    const Light &a = scene.lights[m], &b = loaded.lights[m];
    EXPECT_EQ(a.type, b.type);
    EXPECT_EQ(a.intensity, b.intensity);
    if (a.type != LightType::directional) {
      EXPECT_EQ(a.position, b.position);
      EXPECT_EQ(a.range, b.range);
      EXPECT_EQ(a.attenuation, b.attenuation);
    }
    if (a.type != LightType::point) {
      EXPECT_EQ(a.direction, b.direction);
    }
    if (a.type == LightType::spot) {
      EXPECT_EQ(a.inner_cone_angle, b.inner_cone_angle);
      EXPECT_EQ(a.outer_cone_angle, b.outer_cone_angle);
    }
  }
  EXPECT_EQ(loaded.materials[0].diffuse_pass, "DiffCol");
  EXPECT_EQ(loaded.materials[1].specular_pass, "GlossCol");
  EXPECT_EQ(colour_passes_used(loaded), (std::vector<std::string>{"DiffCol", "GlossCol"}));
}

// Each bad light is refused with one message naming the light's index and the key.
TEST(LightTypes, BadLightsAreInputErrorsNamingTheLightAndTheKey) {
  const std::string head =
      R"({"observer": [0, 0, 5], "materials": [{"ambient": [0, 0, 0], "diffuse": [1, 1, 1],)"
      R"( "specular": [0, 0, 0], "shininess": 1}], "lights": [{"position": [0, 0, 1],)"
      R"( "intensity": [1, 1, 1]}, )";
  const std::pair<const char*, const char*> cases[] = {
      {R"({"type": "directional", "direction": [0, 0, 0], "intensity": [1, 1, 1]})",
       "lights[1].direction must not be zero"},
      {R"({"type": "spot", "position": [0, 0, 1], "direction": [0, 0, 0], "intensity": [1, 1, 1]})",
       "lights[1].direction must not be zero"},
      {R"({"type": "spot", "position": [0, 0, 1], "direction": [0, 0, -1], "intensity": [1, 1, 1], "inner_cone_angle": 0.5, "outer_cone_angle": 0.5})",
       "lights[1].outer_cone_angle must be greater than inner_cone_angle"},
      {R"({"type": "spot", "position": [0, 0, 1], "direction": [0, 0, -1], "intensity": [1, 1, 1], "outer_cone_angle": 1.6})",
       "lights[1].outer_cone_angle must be in [0, pi/2]"},
      {R"({"type": "spot", "position": [0, 0, 1], "direction": [0, 0, -1], "intensity": [1, 1, 1], "inner_cone_angle": -0.1})",
       "lights[1].inner_cone_angle must be in [0, pi/2]"},
      {R"({"position": [0, 0, 1], "intensity": [1, 1, 1], "attenuation": [1, -1, 0]})",
       "lights[1].attenuation must be >= 0"},
      {R"({"position": [0, 0, 1], "intensity": [1, 1, 1], "attenuation": [0, 0, 0]})",
       "lights[1].attenuation must not be all 0"},
      {R"({"type": "directional", "position": [0, 0, 1], "direction": [0, 0, -1], "intensity": [1, 1, 1]})",
       "lights[1].position is not allowed on a directional light"},
      {R"({"type": "directional", "direction": [0, 0, -1], "intensity": [1, 1, 1], "range": 2})",
       "lights[1].range is not allowed on a directional light"},
      {R"({"type": "directional", "direction": [0, 0, -1], "intensity": [1, 1, 1], "attenuation": [0, 0, 1]})",
       "lights[1].attenuation is not allowed on a directional light"},
      {R"({"position": [0, 0, 1], "direction": [0, 0, -1], "intensity": [1, 1, 1]})",
       "lights[1].direction is not allowed on a point light"},
      {R"({"type": "area", "position": [0, 0, 1], "intensity": [1, 1, 1]})",
       "lights[1].type must be \"point\", \"directional\" or \"spot\""},
      {R"({"type": "spot", "position": [0, 0, 1], "intensity": [1, 1, 1]})",
       "missing required key 'direction' in lights[1]"},
  };
  for (const auto& [light, problem] : cases) {
    try {
      parse_scene(head + light + "]}", "bad.json");
      ADD_FAILURE() << "accepted: " << light;
    } catch (const Error& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind("bad.json: ", 0), 0u) << message;
      EXPECT_NE(message.find(problem), std::string::npos) << message << "\nwanted: " << problem;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
}

TEST(LightTypes, AMissingColourPassIsAnErrorNamingThePassAndTheGBuffer) {
  Scene scene = one_light_scene(Light{{0, 0, 3}, kIntensity});
  scene.materials[0].diffuse_pass = "DiffCol";
  GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  pixel.name = "g.exr";
  try {
    shared_context().shade(pixel, scene);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "g.exr: no colour pass 'DiffCol', which materials[0].diffuse_pass names");
  }
}

}  // namespace
}  // namespace phongcl::testing
