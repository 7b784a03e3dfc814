// Several devices shading one frame in bands. Without POCL_DEVICES the group is two
// contexts on the default device; ctest also runs these with POCL_DEVICES="pthread pthread"
// (two PoCL devices on one platform, tests/CMakeLists.txt).
#include <cstdlib>
#include <cstring>

#include "test_helpers.hpp"

namespace phongcl::testing {
namespace {

DeviceGroup two_or_more_devices() {
  const std::vector<int> platform = parse_device_list("all");
  if (platform.size() >= 2) return DeviceGroup(platform);
  const int device = shared_context().device().index;
  return DeviceGroup({device, device});
}

TEST(DeviceGroup, PoclDevicesGivesTwoDevicesOnOnePlatform) {
  const char* pocl_devices = std::getenv("POCL_DEVICES");
  if (pocl_devices == nullptr || std::strcmp(pocl_devices, "pthread pthread") != 0) {
    GTEST_SKIP() << "run by ctest with POCL_DEVICES=\"pthread pthread\"";
  }
  EXPECT_EQ(parse_device_list("all").size(), 2u);
  EXPECT_EQ(two_or_more_devices().size(), 2u);
}

TEST(DeviceGroup, TheSplitIsBitIdenticalToOneDevice) {
  DeviceGroup group = two_or_more_devices();
  ASSERT_GE(group.size(), 2u);
  SyntheticOptions options;
  options.width = 203;  // rows of an odd number of pixels: bands of 16 rows
  options.height = 97;
  options.light_count = 40;
  for (Mode mode : kAllModes) {
    ShadeOptions shade;
    shade.mode = mode;
    shade.aov = mode == Mode::precise;
    // Several frames, so that the bands move with the measured speeds.
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      options.seed = seed;
      const SceneAndGBuffer frame = make_synthetic(options);
      const Image one = shared_context().shade(frame.gbuffer, frame.scene, shade);
      const Image split = group.shade(frame.gbuffer, frame.scene, shade);
      EXPECT_EQ(split.channels, one.channels);
      EXPECT_TRUE(split.planes == one.planes) << to_string(mode) << " frame " << seed;
      const std::vector<int> rows = group.last_band_rows();
      int total = 0, bands = 0;
      for (std::size_t member = 0; member < rows.size(); ++member) {
        total += rows[member];
        bands += rows[member] > 0;
        // Every band but the last holds whole vectors of 16 pixels.
        if (member + 1 < rows.size()) {
          EXPECT_EQ(rows[member] * options.width % 16, 0);
        }
      }
      EXPECT_EQ(total, options.height);
      EXPECT_GE(bands, 2) << "the frame was not split";
    }
  }
}

// Into an image that holds another frame (more channels, other values): the bands cover
// every pixel of it, so what the image held before leaves no trace.
TEST(DeviceGroup, AnImageReusedForAnotherFrameIsThatFramesAlone) {
  DeviceGroup group = two_or_more_devices();
  SyntheticOptions options;
  options.width = 96;
  options.height = 70;
  options.light_count = 8;
  const SceneAndGBuffer first = make_synthetic(options);
  options.seed = 2;
  const SceneAndGBuffer second = make_synthetic(options);
  ShadeOptions with_aov;
  with_aov.aov = true;
  Image image;
  group.shade(first.gbuffer, first.scene, with_aov, image);
  group.shade(second.gbuffer, second.scene, {}, image);
  const Image alone = shared_context().shade(second.gbuffer, second.scene);
  EXPECT_EQ(image.channels, alone.channels);
  EXPECT_TRUE(image.planes == alone.planes);
}

TEST(DeviceGroup, BandsCarryTheColourPassesAndEveryLightType) {
  DeviceGroup group = two_or_more_devices();
  SyntheticOptions options;
  options.width = 160;
  options.height = 90;
  options.light_count = 12;
  options.light_type = LightType::spot;
  options.attenuation = {1, 0.1f, 0.05f};
  options.colour_passes = true;
  SceneAndGBuffer frame = make_synthetic(options);
  frame.scene.lights[0].type = LightType::directional;
  frame.scene.lights[0].direction = {0.2f, -1, 0.1f};
  frame.scene.lights[0].attenuation = {1, 0, 0};
  const Image one = shared_context().shade(frame.gbuffer, frame.scene);
  const Image split = group.shade(frame.gbuffer, frame.scene);
  EXPECT_TRUE(split.planes == one.planes);
}

TEST(DeviceGroup, AMaterialErrorNamesTheFramesPixel) {
  DeviceGroup group = two_or_more_devices();
  SyntheticOptions options;
  options.width = 32;
  options.height = 32;
  SceneAndGBuffer frame = make_synthetic(options);
  frame.gbuffer.material.assign(frame.gbuffer.pixel_count(), 0);
  frame.gbuffer.material[1000] = 5;  // pixel (8, 31), in the second band
  try {
    group.shade(frame.gbuffer, frame.scene);
    FAIL() << "expected phongcl::Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("pixel (8, 31)"), std::string::npos) << error.what();
  }
}

TEST(DeviceGroup, DeviceListsParse) {
  EXPECT_EQ(parse_device_list("0,0"), (std::vector<int>{0, 0}));
  EXPECT_FALSE(parse_device_list("all").empty());
  EXPECT_THROW(parse_device_list("0,"), Error);
  EXPECT_THROW(parse_device_list("gpu"), Error);
  const std::string first = list_devices().front().selector;  // "pocl:0"
  EXPECT_EQ(parse_device_list(first + ",0"), (std::vector<int>{0, 0}));
  EXPECT_THROW(DeviceGroup(std::vector<int>{}), Error);
  EXPECT_THROW(DeviceGroup({1000}), Error);
}

// Whole 16-row steps in proportion to the weights, the rows that fill no step to the last
// band, every row in exactly one band, in order.
TEST(SplitRows, WholeTileStepsInProportionTheRestLast) {
  auto rows_of = [](const std::vector<RowBand>& bands) {
    std::vector<int> rows;
    int next_row = 0;
    for (const RowBand& band : bands) {
      EXPECT_EQ(band.first_row, next_row);
      next_row += band.rows;
      rows.push_back(band.rows);
    }
    return rows;
  };
  EXPECT_EQ(rows_of(split_rows(97, {1, 1})), (std::vector<int>{48, 49}));    // 6 steps + 1 row
  EXPECT_EQ(rows_of(split_rows(160, {3, 1})), (std::vector<int>{128, 32}));  // 7.5: 8 steps
  EXPECT_EQ(rows_of(split_rows(64, {1, 0, 1})), (std::vector<int>{32, 0, 32}));
  EXPECT_EQ(rows_of(split_rows(10, {1, 1})), (std::vector<int>{0, 10}));  // no whole step
  EXPECT_EQ(rows_of(split_rows(300, {1})), (std::vector<int>{300}));
}

}  // namespace
}  // namespace phongcl::testing
