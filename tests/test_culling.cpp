// Skipping what the scene does not need: culled lights change nothing beyond float
// rounding, tolerance skips stay within their bound, and the statistics add up.
#include <algorithm>
#include <filesystem>
#include <phongcl/testing/stress.hpp>

#include "reference_model.hpp"
#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

SceneAndGBuffer ranged_scene(int lights) {
  SyntheticOptions options;
  options.width = 96;
  options.height = 64;
  options.light_count = lights;
  options.floor_size = 50;
  options.light_range = 3;
  return make_synthetic(options);
}

TEST(Culling, RangedLightsAreCulledPerTileWithoutChangingTheResult) {
  const SceneAndGBuffer input = ranged_scene(512);
  ShadeStats stats;
  ShadeOptions options;
  options.collect_stats = true;
  Image image;
  stats = shared_context().shade(input.gbuffer, input.scene, options, image);
  const ErrorStats error = compare_images(image, reference_shade(input.gbuffer, input.scene));
  EXPECT_LE(error.max_relative, relative_bound(Mode::precise));
  EXPECT_GT(stats.pairs_total, 0u);
  EXPECT_LT(stats.pairs_evaluated * 10, stats.pairs_total);  // most pairs are skipped
  EXPECT_EQ(stats.tile_size, 16);
}

TEST(Culling, LightsBehindEverySurfaceOfATileAreCulled) {
  // A floor facing +z, lit from below: no light can reach it, so nothing is evaluated,
  // and the image is the ambient part alone.
  const GBuffer floor = floor_facing_up(64, 32);
  Scene scene;
  scene.observer = {3, 1, 5};
  scene.materials = {material({0.1f, 0.2f, 0.3f}, {0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f}, 8)};
  for (int m = 0; m < 20; ++m) scene.lights.push_back({{float(m) * 0.3f, 1, -0.5f}, {1, 1, 1}, 0});
  ShadeStats stats;
  ShadeOptions options;
  options.collect_stats = true;
  Image image;
  stats = shared_context().shade(floor, scene, options, image);
  EXPECT_EQ(stats.pairs_evaluated, 0u);
  EXPECT_EQ(stats.pairs_total, 20u * floor.pixel_count());
  EXPECT_LE(compare_images(image, reference_shade(floor, scene)).max_relative, 1e-6);
}

TEST(Culling, LightsBarelyInFrontOfEverySurfaceAreKept) {
  // Lights 100 away at elevation 1e-7 over a tilted diffuse-only sheet: N.(L - p) is
  // within the culling margin of zero but positive, so the lights must stay; culled, every
  // pixel would lose its whole value.
  const std::vector<StressCase> cases = stress_cases();
  const auto found = std::find_if(cases.begin(), cases.end(), [](const StressCase& c) {
    return c.name == "diffuse only, tilted, cos(theta_n) about 1e-07";
  });
  ASSERT_NE(found, cases.end());
  StressCase c = *found;
  ShadeStats stats;
  ShadeOptions options;
  options.collect_stats = true;
  options.culling = Culling::always;
  Image image;
  stats = shared_context().shade(c.gbuffer, c.scene, options, image);
  EXPECT_EQ(stats.pairs_evaluated, stats.pairs_total);
  EXPECT_LE(compare_images(image, reference_shade(c.gbuffer, c.scene)).max_relative,
            relative_bound(Mode::precise));
}

TEST(Culling, BackgroundPixelsAndTilesCostNothing) {
  GBuffer gbuffer(64, 64);  // only the top-left tile has geometry
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      gbuffer.set_pixel(std::size_t(y) * 64 + std::size_t(x), {float(x), float(y), 0}, {0, 0, 1});
    }
  }
  Scene scene;
  scene.observer = {8, 8, 10};
  scene.materials = {material({0.1f, 0.1f, 0.1f}, {0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f}, 8)};
  scene.lights = {{{8, 8, 4}, {1, 1, 1}, 0}, {{0, 0, 0}, {0, 0, 0}, 0}};  // one of zero intensity
  ShadeStats stats;
  ShadeOptions options;
  options.collect_stats = true;
  options.light_count_aov = true;
  options.culling = Culling::always;  // one light in front: culling would not pay
  Image image;
  stats = shared_context().shade(gbuffer, scene, options, image);
  EXPECT_EQ(stats.pairs_total, 256u);      // 256 surface pixels x 1 light: background and the
  EXPECT_EQ(stats.pairs_evaluated, 256u);  // zero-intensity light are not counted
  const float* counts = image.plane(image.channel_index("lightcount"));
  EXPECT_EQ(counts[0], 1.0f);
  EXPECT_EQ(counts[63 * 64 + 63], 0.0f);  // a background tile has an empty list
}

TEST(Culling, AutomaticCullingSkipsThePassWhereItCannotPay) {
  // 64 unranged lights above spheres on a floor: few lights lie behind a whole tile, so
  // culling would cost more than it saves and is skipped (one tile, every light), with
  // the same result as culling every tile.
  SyntheticOptions synthetic;
  synthetic.width = synthetic.height = 128;
  const SceneAndGBuffer input = make_synthetic(synthetic);
  ShadeStats automatic_stats, culled_stats;
  ShadeOptions options;
  options.collect_stats = true;
  Image automatic;
  automatic_stats = shared_context().shade(input.gbuffer, input.scene, options, automatic);
  options.culling = Culling::always;
  Image culled;
  culled_stats = shared_context().shade(input.gbuffer, input.scene, options, culled);
  EXPECT_EQ(automatic_stats.pairs_evaluated, automatic_stats.pairs_total);
  EXPECT_LT(culled_stats.pairs_evaluated, culled_stats.pairs_total);
  EXPECT_EQ(automatic_stats.pairs_total, culled_stats.pairs_total);
  const Image reference = reference_shade(input.gbuffer, input.scene);
  EXPECT_LE(compare_images(automatic, reference).max_relative, relative_bound(Mode::precise));
  EXPECT_LE(compare_images(culled, reference).max_relative, relative_bound(Mode::precise));
}

TEST(Culling, ScenesWithoutSpecularGiveTheSameResult) {
  SceneAndGBuffer input = ranged_scene(64);
  for (Light& light : input.scene.lights) light.range = 0;
  for (Material& m : input.scene.materials) m.specular = {0, 0, 0};
  for (Mode mode : kAllModes) {
    const ErrorStats error =
        compare_images(shared_context().shade(input.gbuffer, input.scene, mode),
                       reference_shade(input.gbuffer, input.scene));
    EXPECT_LE(error.max_relative, relative_bound(mode)) << to_string(mode);
  }
}

TEST(Culling, ToleranceSkipsStayWithinTheToleranceAndSkipMore) {
  SceneAndGBuffer input = ranged_scene(512);
  const Image truth = reference_shade(input.gbuffer, input.scene);
  std::uint64_t exact_pairs = 0;
  for (double tolerance : {0.0, 1e-4, 1e-2}) {
    ShadeOptions options;
    options.collect_stats = true;
    options.tolerance = tolerance;
    Image image;
    const ShadeStats stats = shared_context().shade(input.gbuffer, input.scene, options, image);
    const ErrorStats error = compare_images(image, truth);
    EXPECT_LE(error.max_relative, tolerance + relative_bound(Mode::precise)) << tolerance;
    if (tolerance == 0) {
      exact_pairs = stats.pairs_evaluated;
    } else {
      EXPECT_LT(stats.pairs_evaluated, exact_pairs) << tolerance;
    }
  }
}

TEST(Culling, RenderStatsAndLightCountHeatMap) {
  const std::filesystem::path dir = fresh_temp_dir("culling");
  const SceneAndGBuffer input = ranged_scene(256);
  save_gbuffer(input.gbuffer, (dir / "g.exr").string());
  save_scene(input.scene, (dir / "s.json").string());
  const ToolResult result = run_tool("render --gbuffer " + (dir / "g.exr").string() + " --scene " +
                                         (dir / "s.json").string() + " --out " +
                                         (dir / "o.exr").string() + " --stats --aov lightcount",
                                     dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.err.find("pixel-light pairs evaluated"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("kernel"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "o.exr.lightcount.png"));
  const Image written = load_image((dir / "o.exr").string());
  EXPECT_NO_THROW(written.channel_index("lightcount"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace phongcl::testing

namespace phongcl::testing {
namespace {

// Light blocks follow light indices, not list positions (kernels/phong.cl), and a culled
// light adds exactly 0 where it is dropped: culled and unculled images are the same bits,
// also with many more lights than one block and every light type.
TEST(Culling, CulledImagesAreBitIdenticalToUnculledOnes) {
  SyntheticOptions options;
  options.width = 96;
  options.height = 80;
  options.light_count = 700;  // three blocks of 256
  options.light_range = 6;
  SceneAndGBuffer input = make_synthetic(options);
  for (std::size_t m = 0; m < input.scene.lights.size(); m += 5) {
    Light& light = input.scene.lights[m];
    light.range = 0;
    if (m % 3 == 0) {
      light.type = LightType::spot;
      light.direction = {0.1f, -1, 0.2f};
      light.outer_cone_angle = 0.4f;
    }
  }
  for (Mode mode : kAllModes) {
    ShadeOptions culled, whole;
    culled.mode = whole.mode = mode;
    culled.culling = Culling::always;
    whole.culling = Culling::never;
    ShadeStats stats;
    culled.collect_stats = true;
    Image a;
    stats = shared_context().shade(input.gbuffer, input.scene, culled, a);
    const Image b = shared_context().shade(input.gbuffer, input.scene, whole);
    EXPECT_TRUE(a.planes == b.planes) << to_string(mode);
    EXPECT_LT(stats.pairs_evaluated, stats.pairs_total / 2) << "culling dropped too little to test";
  }
}

}  // namespace
}  // namespace phongcl::testing

namespace phongcl::testing {
namespace {

// Lights whose range covers a few pixels (the million-light floor's scale, 0.1 units a
// pixel) get tiles shorter than their 16 columns: far fewer pairs, the same bits.
TEST(Culling, ShortRangesGetShorterTilesWithTheSameBits) {
  LightFieldOptions options;
  options.width = options.height = 128;
  options.light_count = 3906;  // a floor of 12.5 units: 0.098 units a pixel
  const SceneAndGBuffer field = make_light_field(options);
  // The pairs the image needs: each pixel with the lights whose range reaches it.
  std::uint64_t needed = 0;
  const GBuffer& g = field.gbuffer;
  for (std::size_t i = 0; i < g.pixel_count(); ++i) {
    for (const Light& light : field.scene.lights) {
      const double dx = double(light.position[0]) - g.position_x[i],
                   dy = double(light.position[1]) - g.position_y[i],
                   dz = double(light.position[2]) - g.position_z[i];
      needed += dx * dx + dy * dy + dz * dz < double(light.range) * double(light.range) ? 1 : 0;
    }
  }
  for (Mode mode : kAllModes) {
    ShadeOptions culled, whole;
    culled.mode = whole.mode = mode;
    culled.culling = Culling::always;
    culled.collect_stats = true;
    whole.culling = Culling::never;
    Image a;
    const ShadeStats stats = shared_context().shade(field.gbuffer, field.scene, culled, a);
    const Image b = shared_context().shade(field.gbuffer, field.scene, whole);
    EXPECT_TRUE(a.planes == b.planes) << to_string(mode);
    EXPECT_EQ(stats.tile_size, 16);
    EXPECT_LT(stats.tile_rows, 16);
    EXPECT_LT(stats.pairs_evaluated, 3 * needed)
        << "tiles of 16x" << stats.tile_rows << ", " << needed << " pairs needed";
  }
}

}  // namespace
}  // namespace phongcl::testing
