// G-buffer files as renderers write them, not as save_gbuffer does: half-float and mixed
// per-channel formats, a data window away from the origin (border and overscan renders),
// layer and pass names in another case; and the files phongcl writes, as other programs
// read them (exact channel names, float, the data window at the origin).
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

namespace fs = std::filesystem;

// How a renderer lays out its file: a format per channel (empty: every channel float)
// and the data window's place inside a display window (0 x 0: the data window).
struct Layout {
  std::vector<OIIO::TypeDesc> formats;
  int x = 0, y = 0;
  int full_width = 0, full_height = 0;
};

// Writes width x height pixels (interleaved floats, converted to each channel's format).
void write_exr(const std::string& file, int width, int height,
               const std::vector<std::string>& channels, const std::vector<float>& pixels,
               const Layout& layout = {}) {
  OIIO::ImageSpec spec(width, height, int(channels.size()), OIIO::TypeDesc::FLOAT);
  spec.channelnames = channels;
  spec.alpha_channel = -1;
  if (!layout.formats.empty()) {
    ASSERT_EQ(layout.formats.size(), channels.size());
    spec.channelformats = layout.formats;
  }
  spec.x = layout.x;
  spec.y = layout.y;
  spec.full_x = spec.full_y = 0;
  spec.full_width = layout.full_width > 0 ? layout.full_width : width;
  spec.full_height = layout.full_height > 0 ? layout.full_height : height;
  auto out = OIIO::ImageOutput::create(file);
  ASSERT_TRUE(out) << OIIO::geterror();
  ASSERT_TRUE(out->open(file, spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

// The G-buffer the files below hold, pixel i of `width`: values a half float holds
// exactly (multiples of 1/16 below 64, small integers), a background pixel (NaN) every
// 11th, materials 0 to 2 and a DiffCol pass. `offset` is added to the positions' x and
// z, where a file keeps them as float: then they are values a half cannot hold.
struct Expected {
  GBuffer gbuffer;
  std::vector<float> pixels;  // interleaved in the order of kChannels
};

const std::vector<std::string> kChannels = {
    "P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "material", "DiffCol.R", "DiffCol.G", "DiffCol.B"};

Expected expected_gbuffer(int width, int height, float offset = 0) {
  Expected e;
  e.gbuffer = GBuffer(width, height);
  e.gbuffer.material.assign(e.gbuffer.pixel_count(), 0);
  GBuffer::ColourPass& pass = e.gbuffer.colour_passes["DiffCol"];
  for (std::vector<float>* plane : {&pass.r, &pass.g, &pass.b}) {
    plane->resize(e.gbuffer.pixel_count());
  }
  for (std::size_t i = 0; i < e.gbuffer.pixel_count(); ++i) {
    const int x = int(i % std::size_t(width)), y = int(i / std::size_t(width));
    const float px =
        i % 11 == 4 ? std::numeric_limits<float>::quiet_NaN() : offset + float(x) * 0.25f - 3.0f;
    const std::vector<float> values = {px,
                                       float(y) * 0.5f,
                                       offset - float(x % 7) - 0.125f,
                                       0.5f * float(i % 3),
                                       1.0f,
                                       -0.25f * float(i % 5),
                                       float(i % 3),
                                       float(i % 16) / 16,
                                       0.75f,
                                       float(y % 8) / 8};
    e.gbuffer.set_pixel(i, {values[0], values[1], values[2]}, {values[3], values[4], values[5]},
                        int32_t(values[6]));
    pass.r[i] = values[7];
    pass.g[i] = values[8];
    pass.b[i] = values[9];
    e.pixels.insert(e.pixels.end(), values.begin(), values.end());
  }
  return e;
}

bool same(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void expect_same_plane(const std::vector<float>& actual, const std::vector<float>& expected,
                       const char* what) {
  ASSERT_EQ(actual.size(), expected.size()) << what;
  std::size_t differing = 0, first = 0;
  for (std::size_t i = 0; i < actual.size(); ++i) {
    if (!same(actual[i], expected[i]) && differing++ == 0) first = i;
  }
  EXPECT_EQ(differing, 0u) << what << ": first at " << first << ": " << actual[first] << " vs "
                           << expected[first];
}

// Every plane the same values (NaN as NaN), and the same size and first row.
void expect_same_gbuffer(const GBuffer& actual, const GBuffer& expected) {
  ASSERT_EQ(actual.width, expected.width);
  ASSERT_EQ(actual.height, expected.height);
  EXPECT_EQ(actual.first_row, expected.first_row);
  expect_same_plane(actual.position_x, expected.position_x, "P.X");
  expect_same_plane(actual.position_y, expected.position_y, "P.Y");
  expect_same_plane(actual.position_z, expected.position_z, "P.Z");
  expect_same_plane(actual.normal_x, expected.normal_x, "N.X");
  expect_same_plane(actual.normal_y, expected.normal_y, "N.Y");
  expect_same_plane(actual.normal_z, expected.normal_z, "N.Z");
  EXPECT_EQ(actual.material, expected.material);
  ASSERT_EQ(actual.colour_passes.size(), expected.colour_passes.size());
  for (const auto& [name, pass] : expected.colour_passes) {
    ASSERT_EQ(actual.colour_passes.count(name), 1u) << name;
    const GBuffer::ColourPass& got = actual.colour_passes.at(name);
    expect_same_plane(got.r, pass.r, "R");
    expect_same_plane(got.g, pass.g, "G");
    expect_same_plane(got.b, pass.b, "B");
  }
}

// Three materials, a light over the middle, one material naming DiffCol.
Scene scene_for_files() {
  Scene scene;
  scene.observer = {1, 20, 30};
  scene.materials = {material({0.1f, 0.1f, 0.1f}, {0.6f, 0.5f, 0.4f}, {0.3f, 0.3f, 0.3f}, 8),
                     material({0.2f, 0.1f, 0.0f}, {0.2f, 0.7f, 0.1f}, {0.5f, 0.5f, 0.5f}, 30),
                     material({0.0f, 0.1f, 0.2f}, {0.4f, 0.4f, 0.9f}, {0.0f, 0.0f, 0.0f}, 1)};
  scene.materials[1].diffuse_pass = "DiffCol";
  Light light;
  light.position = {2, 15, 10};
  light.intensity = {1, 0.9f, 0.8f};
  scene.lights = {light};
  return scene;
}

class RendererFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fresh_temp_dir(
        "renderer_files_" +
        std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

TEST_F(RendererFiles, HalfChannelsReadAsTheValuesTheyHold) {
  // Blender's "half" precision: every channel, the material index and the pass too.
  const Expected e = expected_gbuffer(23, 70);
  Layout half;
  half.formats.assign(kChannels.size(), OIIO::TypeDesc::HALF);
  write_exr(path("half.exr"), 23, 70, kChannels, e.pixels, half);
  {
    auto in = OIIO::ImageInput::open(path("half.exr"));
    ASSERT_TRUE(in);
    ASSERT_EQ(in->spec().format, OIIO::TypeDesc::HALF) << "the file is not what the test means";
  }
  expect_same_gbuffer(load_gbuffer(path("half.exr"), {}, {"DiffCol"}), e.gbuffer);
  expect_same_gbuffer(load_gbuffer_rows(path("half.exr"), 17, 40, {}, {"DiffCol"}),
                      e.gbuffer.rows(17, 40));
}

TEST_F(RendererFiles, MixedPerChannelFormatsReadEachChannelInItsOwn) {
  // Positions float (values a half cannot hold), normals and material half, the pass
  // mixed: the runs of adjacent channels read at once cross the formats.
  const Expected e = expected_gbuffer(23, 70, 1000.0625f);
  const OIIO::TypeDesc F = OIIO::TypeDesc::FLOAT, H = OIIO::TypeDesc::HALF;
  Layout mixed;
  mixed.formats = {F, F, F, H, H, H, H, H, F, H};
  write_exr(path("mixed.exr"), 23, 70, kChannels, e.pixels, mixed);
  {
    auto in = OIIO::ImageInput::open(path("mixed.exr"));
    ASSERT_TRUE(in);
    ASSERT_FALSE(in->spec().channelformats.empty()) << "the file is not what the test means";
  }
  expect_same_gbuffer(load_gbuffer(path("mixed.exr"), {}, {"DiffCol"}), e.gbuffer);
  expect_same_gbuffer(load_gbuffer_rows(path("mixed.exr"), 33, 37, {}, {"DiffCol"}),
                      e.gbuffer.rows(33, 37));
}

TEST_F(RendererFiles, ADataWindowAwayFromTheOriginReadsAsTheSamePixelsAtTheOrigin) {
  const int width = 23, height = 70;
  const Expected e = expected_gbuffer(width, height);
  write_exr(path("origin.exr"), width, height, kChannels, e.pixels);
  // A border render (the window inside a larger display window) and an overscan one (a
  // window starting left of and above the display window).
  Layout border, overscan;
  border.x = 37;
  border.y = 21;
  border.full_width = 120;
  border.full_height = 100;
  overscan.x = -5;
  overscan.y = -9;
  overscan.full_width = 16;
  overscan.full_height = 50;
  write_exr(path("border.exr"), width, height, kChannels, e.pixels, border);
  write_exr(path("overscan.exr"), width, height, kChannels, e.pixels, overscan);
  const GBuffer at_origin = load_gbuffer(path("origin.exr"), {}, {"DiffCol"});
  expect_same_gbuffer(at_origin, e.gbuffer);
  for (const char* name : {"border.exr", "overscan.exr"}) {
    SCOPED_TRACE(name);
    EXPECT_EQ(gbuffer_size(path(name)), std::make_pair(width, height));
    expect_same_gbuffer(load_gbuffer(path(name), {}, {"DiffCol"}), at_origin);
    // Bands across zip's 16-line blocks, one row, the last rows.
    for (const auto& [first, rows] :
         std::vector<std::pair<int, int>>{{0, 16}, {5, 33}, {69, 1}, {40, 30}}) {
      SCOPED_TRACE("rows " + std::to_string(first) + " + " + std::to_string(rows));
      expect_same_gbuffer(load_gbuffer_rows(path(name), first, rows, {}, {"DiffCol"}),
                          at_origin.rows(first, rows));
    }
    EXPECT_THROW(load_gbuffer_rows(path(name), 60, 11), Error);  // row 70 is not in it
  }
  // The limits hold for the data window, not the display window (120 x 100 here).
  Limits exact;
  exact.max_width = width;
  exact.max_height = height;
  exact.max_pixels = std::size_t(width) * height;
  EXPECT_NO_THROW(load_gbuffer(path("border.exr"), exact));
  exact.max_width = width - 1;
  EXPECT_THROW(load_gbuffer(path("border.exr"), exact), Error);
}

TEST_F(RendererFiles, ABorderRenderShadesInBandsAsTheSameFrameAtTheOrigin) {
  const int width = 23, height = 70;
  const Expected e = expected_gbuffer(width, height);
  Layout border;
  border.x = 11;
  border.y = 45;
  border.full_width = 64;
  border.full_height = 128;
  write_exr(path("origin.exr"), width, height, kChannels, e.pixels);
  write_exr(path("border.exr"), width, height, kChannels, e.pixels, border);
  const Scene scene = scene_for_files();
  DeviceGroup devices;
  save_image(devices.shade(load_gbuffer(path("origin.exr"), {}, {"DiffCol"}), scene),
             path("whole.exr"));
  ShadeStats stats;
  ShadeOptions options;
  options.collect_stats = true;
  stats = shade_file_to_exr(devices, path("border.exr"), scene, options, path("banded.exr"), {}, {},
                            32);
  EXPECT_EQ(stats.bands, 3);
  EXPECT_EQ(file_bytes(path("banded.exr")), file_bytes(path("whole.exr")));
}

TEST_F(RendererFiles, LayerAndPassNamesInAnotherCaseAreTheSameChannels) {
  // Blender multilayer names as another program (or a rename) spells them, the channels of
  // one triple included: position.x for Position.X, diffcol for DiffCol.
  const Expected e = expected_gbuffer(9, 6);
  const std::vector<std::string> channels = {
      "viewlayer.position.x", "ViewLayer.POSITION.Y", "VIEWLAYER.Position.z", "viewlayer.normal.x",
      "viewlayer.normal.y",   "viewlayer.normal.z",   "ViewLayer.indexma.x",  "viewlayer.diffcol.r",
      "VIEWLAYER.DIFFCOL.G",  "ViewLayer.Diffcol.b"};
  write_exr(path("cased.exr"), 9, 6, channels, e.pixels);
  expect_same_gbuffer(load_gbuffer(path("cased.exr"), {}, {"DiffCol"}), e.gbuffer);
  // And the scene may spell the pass in another case than the file.
  const GBuffer lower = load_gbuffer(path("cased.exr"), {}, {"diffcol"});
  ASSERT_EQ(lower.colour_passes.count("diffcol"), 1u);
  EXPECT_EQ(lower.colour_passes.at("diffcol").g, e.gbuffer.colour_passes.at("DiffCol").g);
}

TEST_F(RendererFiles, WrittenFilesHaveTheDocumentedNamesAsFloatAtTheOrigin) {
  // Other programs read these files by the names of docs/formats.md, which phongcl's own
  // reader (case-insensitive) would not check.
  const Expected e = expected_gbuffer(9, 6);
  save_gbuffer(e.gbuffer, path("g.exr"));
  save_image(shared_context().shade(e.gbuffer, scene_for_files(), Mode::precise), path("o.exr"));
  for (const auto& [file, names] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"g.exr", kChannels}, {"o.exr", {"R", "G", "B"}}}) {
    SCOPED_TRACE(file);
    auto in = OIIO::ImageInput::open(path(file));
    ASSERT_TRUE(in);
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<std::string> got = spec.channelnames, want = names;
    std::sort(got.begin(), got.end());
    std::sort(want.begin(), want.end());
    EXPECT_EQ(got, want);
    EXPECT_EQ(spec.format, OIIO::TypeDesc::FLOAT);
    EXPECT_TRUE(spec.channelformats.empty());
    EXPECT_EQ(spec.x, 0);
    EXPECT_EQ(spec.y, 0);
    EXPECT_EQ(spec.full_width, spec.width);
    EXPECT_EQ(spec.full_height, spec.height);
  }
  // The read-back G-buffer, passes and all, is the one written.
  expect_same_gbuffer(load_gbuffer(path("g.exr"), {}, {"DiffCol"}), e.gbuffer);
}

}  // namespace
}  // namespace phongcl::testing
