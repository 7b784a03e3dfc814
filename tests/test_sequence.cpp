// Frame sequences: patterns, and every output of a sequence equal to its frame rendered
// alone (library and tool).
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "test_helpers.hpp"

namespace phongcl::testing {
namespace {

namespace fs = std::filesystem;

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

TEST(FramePath, PatternsFollowPrintf) {
  EXPECT_EQ(frame_path("in/g_%04d.exr", 7), "in/g_0007.exr");
  EXPECT_EQ(frame_path("g_%d.exr", 12), "g_12.exr");
  EXPECT_EQ(frame_path("g_%02d.exr", 123), "g_123.exr");
  EXPECT_EQ(frame_path("100%%_%03d", 5), "100%_005");
  EXPECT_EQ(frame_path("plain.exr", 5), "plain.exr");
  EXPECT_FALSE(has_frame_number("100%%.exr"));
  EXPECT_TRUE(has_frame_number("g_%04d.exr"));
  EXPECT_THROW(frame_path("g_%s.exr", 1), Error);
  EXPECT_THROW(frame_path("g_%d_%d.exr", 1), Error);
  EXPECT_THROW(frame_path("g_%4d.exr", 1), Error);
  EXPECT_THROW(frame_path("g_%", 1), Error);
}

TEST(FramePath, RangesParse) {
  EXPECT_EQ(parse_frame_range("1-16"), std::make_pair(1, 16));
  EXPECT_EQ(parse_frame_range("7"), std::make_pair(7, 7));
  EXPECT_THROW(parse_frame_range("16-1"), Error);
  EXPECT_THROW(parse_frame_range("1-"), Error);
  EXPECT_THROW(parse_frame_range("1:4"), Error);
  EXPECT_THROW(parse_frame_range("-3"), Error);
}

class Sequence : public ::testing::Test {
 protected:
  static constexpr int kFrames = 4;

  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("phongcl_sequence_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "in");
    fs::create_directories(dir_ / "out");
    fs::create_directories(dir_ / "single");
    for (int frame = 1; frame <= kFrames; ++frame) {
      SyntheticOptions options;
      options.width = 80;
      options.height = 45;
      options.light_count = 12;
      options.seed = std::uint32_t(frame);
      options.floor_size = 20.0f + float(frame);
      const SceneAndGBuffer made = make_synthetic(options);
      save_gbuffer(made.gbuffer, frame_path(path("in/g_%04d.exr"), frame));
      save_scene(made.scene, frame_path(path("in/s_%04d.json"), frame));
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  SequenceOptions sequence(const std::string& out_pattern) const {
    SequenceOptions options;
    options.gbuffer_pattern = path("in/g_%04d.exr");
    options.scene_pattern = path("in/s_%04d.json");
    options.out_pattern = path(out_pattern);
    options.first_frame = 1;
    options.last_frame = kFrames;
    return options;
  }

  // The frame shaded alone, as `phongcl render` does it, written under `out`.
  void render_alone(const SequenceOptions& options, int frame, const std::string& out) const {
    const Scene scene = load_scene(frame_path(options.scene_pattern, frame));
    const GBuffer gbuffer = load_gbuffer(frame_path(options.gbuffer_pattern, frame));
    save_image(shared_context().shade(gbuffer, scene, options.shade), out, options.save);
  }

  fs::path dir_;
};

TEST_F(Sequence, EveryOutputEqualsItsFrameRenderedAlone) {
  SequenceOptions options = sequence("out/o_%04d.exr");
  options.shade.aov = true;
  std::vector<int> progress;
  options.progress = [&](int done, int total) {
    EXPECT_EQ(total, kFrames);
    progress.push_back(done);
  };
  DeviceGroup devices;
  render_sequence(devices, options);
  EXPECT_EQ(progress, (std::vector<int>{1, 2, 3, 4}));
  for (int frame = 1; frame <= kFrames; ++frame) {
    const std::string single = frame_path(path("single/o_%04d.exr"), frame);
    render_alone(options, frame, single);
    EXPECT_EQ(file_bytes(frame_path(options.out_pattern, frame)), file_bytes(single))
        << "frame " << frame;
  }
}

TEST_F(Sequence, ExrFramesAreWrittenInBandsAndLightCountFramesWhole) {
  // Only frames with the light-count AOV (its tiles are the whole frame's) are held whole:
  // the others reach frame_written without an image. Both equal their frames alone.
  for (const bool light_count : {false, true}) {
    SequenceOptions options = sequence(light_count ? "out/l_%04d.exr" : "out/o_%04d.exr");
    options.shade.light_count_aov = light_count;
    std::vector<std::size_t> planes;
    options.frame_written = [&](int, const Image& image, const ShadeStats&) {
      planes.push_back(image.planes.size());
    };
    DeviceGroup devices;
    render_sequence(devices, options);
    ASSERT_EQ(planes.size(), std::size_t(kFrames));
    for (int frame = 1; frame <= kFrames; ++frame) {
      EXPECT_EQ(planes[std::size_t(frame - 1)] > 0, light_count) << "frame " << frame;
      const std::string single = frame_path(path("single/o_%04d.exr"), frame);
      render_alone(options, frame, single);
      EXPECT_EQ(file_bytes(frame_path(options.out_pattern, frame)), file_bytes(single))
          << "frame " << frame << (light_count ? " (light-count AOV)" : "");
    }
  }
}

TEST_F(Sequence, OneSceneForEveryFrameAndEightBitOutputs) {
  SequenceOptions options = sequence("out/o_%02d.png");
  options.scene_pattern = frame_path(options.scene_pattern, 2);
  options.save.exposure = 1.5f;
  options.first_frame = 2;
  DeviceGroup devices({shared_context().device().index, shared_context().device().index});
  render_sequence(devices, options);
  EXPECT_FALSE(fs::exists(frame_path(options.out_pattern, 1)));
  for (int frame = 2; frame <= kFrames; ++frame) {
    const std::string single = frame_path(path("single/o_%02d.png"), frame);
    render_alone(options, frame, single);
    EXPECT_EQ(file_bytes(frame_path(options.out_pattern, frame)), file_bytes(single))
        << "frame " << frame;
  }
}

TEST_F(Sequence, AMissingFrameIsNamedAndTheFramesBeforeItAreWritten) {
  fs::remove(frame_path(path("in/g_%04d.exr"), 3));
  SequenceOptions options = sequence("out/o_%04d.exr");
  DeviceGroup devices;
  try {
    render_sequence(devices, options);
    FAIL() << "expected phongcl::Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("g_0003.exr"), std::string::npos) << error.what();
  }
  EXPECT_TRUE(fs::exists(frame_path(options.out_pattern, 2)));
  EXPECT_FALSE(fs::exists(frame_path(options.out_pattern, 3)));
}

TEST_F(Sequence, SeveralFramesNeedANumberedOutput) {
  SequenceOptions options = sequence("out/o.exr");
  DeviceGroup devices;
  EXPECT_THROW(render_sequence(devices, options), Error);
  EXPECT_FALSE(fs::exists(path("out/o.exr")));
}

int run_tool(const std::string& arguments) {
  const int status = std::system((std::string(PHONGCL_TOOL_PATH) + " " + arguments).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST_F(Sequence, TheToolsFramesEqualSeparateRenders) {
  const std::string common =
      " --gbuffer " + path("in/g_%04d.exr") + " --scene " + path("in/s_%04d.json") + " --mode fast";
  ASSERT_EQ(run_tool("render --frames 1-2 --out " + path("out/o_%04d.exr") + common), 0);
  ASSERT_EQ(run_tool("render --frames 1-2 --devices 0,0 --out " + path("out/d_%04d.exr") + common),
            0);
  for (int frame = 1; frame <= 2; ++frame) {
    const std::string single = frame_path(path("single/o_%04d.exr"), frame);
    ASSERT_EQ(
        run_tool("render --mode fast --gbuffer " + frame_path(path("in/g_%04d.exr"), frame) +
                 " --scene " + frame_path(path("in/s_%04d.json"), frame) + " --out " + single),
        0);
    EXPECT_EQ(file_bytes(frame_path(path("out/o_%04d.exr"), frame)), file_bytes(single));
    EXPECT_EQ(file_bytes(frame_path(path("out/d_%04d.exr"), frame)), file_bytes(single));
  }
  // An output pattern that names the inputs is refused before anything is written.
  EXPECT_EQ(
      run_tool("render --frames 1-2 --out " + path("in/g_%04d.exr") + common + " 2>/dev/null"), 1);
  EXPECT_TRUE(fs::exists(frame_path(path("in/g_%04d.exr"), 1)));
}

// shade_to_exr: bands written as they are shaded give the file of one shade.
class ShadeToExr : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("phongcl_shade_to_exr_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    SyntheticOptions options;
    options.width = 96;
    options.height = 300;
    options.light_count = 20;
    made_ = make_synthetic(options);
    made_.gbuffer.name = "frame.exr";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
  SceneAndGBuffer made_;
};

TEST_F(ShadeToExr, BandsWriteTheBytesOfOneShade) {
  DeviceGroup devices;
  for (const bool aov : {false, true}) {
    for (const std::string compression : {"zip", "piz"}) {
      ShadeOptions options;
      options.aov = aov;
      SaveOptions save;
      save.compression = compression;
      const std::string whole = path("whole.exr");
      save_image(devices.shade(made_.gbuffer, made_.scene, options), whole, save);
      // 32 and 96 rows: not save_image's strips (256 rows here); 0: one band of 256 and one
      // of 44.
      for (const int band_rows : {32, 96, 0}) {
        ShadeStats stats;
        options.collect_stats = true;
        const std::string banded = path("banded.exr");
        stats = shade_to_exr(devices, made_.gbuffer, made_.scene, options, banded, save, band_rows);
        const std::string what = "aov " + std::to_string(aov) + ", " + compression + ", bands of " +
                                 std::to_string(band_rows);
        EXPECT_EQ(file_bytes(banded), file_bytes(whole)) << what;
        const int rows = band_rows == 0 ? 256 : band_rows;
        EXPECT_EQ(stats.bands, (300 + rows - 1) / rows) << what;
        EXPECT_GT(stats.pairs_evaluated, 0u) << what;
        fs::remove(banded);
        options.collect_stats = false;
      }
    }
  }
}

TEST_F(ShadeToExr, BandsReadFromTheFileWriteTheBytesOfOneShade) {
  DeviceGroup devices;
  made_.gbuffer.colour_passes.clear();
  save_gbuffer(made_.gbuffer, path("g.exr"));
  for (const bool aov : {false, true}) {
    ShadeOptions options;
    options.aov = aov;
    const std::string whole = path("whole.exr");
    save_image(devices.shade(load_gbuffer(path("g.exr")), made_.scene, options), whole);
    for (const int band_rows : {32, 0}) {
      ShadeStats stats;
      options.collect_stats = true;
      const std::string banded = path("banded.exr");
      stats = shade_file_to_exr(devices, path("g.exr"), made_.scene, options, banded, {}, {},
                                band_rows);
      EXPECT_EQ(file_bytes(banded), file_bytes(whole)) << "aov " << aov << ", " << band_rows;
      EXPECT_EQ(stats.bands, band_rows == 32 ? 10 : 2);
      fs::remove(banded);
      options.collect_stats = false;
    }
  }
  // A bad material index in the seventh band of 32 rows: named by its frame row, after
  // six bands were shaded; nothing written.
  GBuffer bad = made_.gbuffer;
  bad.material.assign(bad.pixel_count(), 0);
  bad.material[std::size_t(200) * 96 + 11] = 4;
  save_gbuffer(bad, path("bad.exr"));
  try {
    shade_file_to_exr(devices, path("bad.exr"), made_.scene, {}, path("out.exr"), {}, {}, 32);
    FAIL() << "no error";
  } catch (const Error& error) {
    EXPECT_EQ(std::string(error.what()),
              path("bad.exr") + ": pixel (11, 200) has material index 4 but the scene has " +
                  std::to_string(made_.scene.materials.size()) + " material" +
                  (made_.scene.materials.size() == 1 ? "" : "s"));
  }
  EXPECT_THROW(shade_file_to_exr(devices, path("missing.exr"), made_.scene, {}, path("out.exr")),
               Error);
  EXPECT_FALSE(fs::exists(path("out.exr")));
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
  }
}

TEST_F(ShadeToExr, ErrorsNameTheFrameAndWriteNothing) {
  DeviceGroup devices;
  const std::string out = path("out.exr");
  auto error_of = [&](const GBuffer& gbuffer, const ShadeOptions& options, const SaveOptions& save,
                      int band_rows) -> std::string {
    try {
      shade_to_exr(devices, gbuffer, made_.scene, options, out, save, band_rows);
    } catch (const Error& error) {
      return error.what();
    }
    return "no error";
  };
  auto contains = [](const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
  };
  // A pixel in the third band of 32 rows: named by its row in the frame.
  GBuffer bad = made_.gbuffer;
  bad.material.assign(bad.pixel_count(), 0);
  bad.material[std::size_t(70) * 96 + 5] = 9;
  EXPECT_TRUE(contains(error_of(bad, {}, {}, 32), "frame.exr: pixel (5, 70) has material index 9"));
  SaveOptions unknown;
  unknown.compression = "lzma";
  EXPECT_TRUE(contains(error_of(made_.gbuffer, {}, unknown, 0), "unknown compression 'lzma'"));
  EXPECT_TRUE(contains(error_of(made_.gbuffer, {}, {}, 40), "a multiple of 32"));
  ShadeOptions light_count;
  light_count.light_count_aov = true;
  EXPECT_TRUE(contains(error_of(made_.gbuffer, light_count, {}, 0), "light-count"));
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(fs::is_empty(dir_)) << "a temporary file was left";
}

}  // namespace
}  // namespace phongcl::testing
