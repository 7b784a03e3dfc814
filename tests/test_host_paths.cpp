// The host's paths that the model tests do not walk: the scene reader's refusal of a key
// given twice at every depth, tolerance skips (switched off by colour passes; the bound
// per pixel where ranged lights are far into their range), sequences whose frames name
// different colour passes of one G-buffer, statistics summed over bands, and the tool's
// frame handling.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "reference_model.hpp"
#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

namespace fs = std::filesystem;

// --- The scene reader: a key given twice, at every depth ----------------------------------

// A valid scene with two materials and two lights, each with the same keys as its sibling;
// `extra_*` is put at the end of that object.
std::string scene_text(const std::string& extra_top = "", const std::string& extra_material = "",
                       const std::string& extra_light = "",
                       const std::string& light_position = "[1, 2, 3]") {
  return R"({"observer": [0, 0, 5], "materials": [)"
         R"({"ambient": [0.1, 0.1, 0.1], "diffuse": [0.5, 0.5, 0.5], "specular": [0, 0, 0],)"
         R"( "shininess": 1},)"
         R"({"name": "b", "ambient": [0.1, 0.1, 0.1], "diffuse": [0.5, 0.5, 0.5],)"
         R"( "specular": [0.2, 0.2, 0.2], "shininess": 8)" +
         extra_material + R"(}], "lights": [{"position": [0, 1, 2], "intensity": [1, 1, 1]},)" +
         R"({"position": )" + light_position + R"(, "intensity": [1, 1, 1], "range": 4)" +
         extra_light + "}]" + extra_top + "}";
}

// The message parse_scene gives for `text`, or "no error".
std::string refusal(const std::string& text) {
  try {
    parse_scene(text, "s.json");
  } catch (const Error& error) {
    return error.what();
  }
  return "no error";
}

TEST(SceneKeys, SiblingObjectsMayShareTheirKeys) {
  const Scene scene = parse_scene(scene_text(), "s.json");
  EXPECT_EQ(scene.materials.size(), 2u);
  EXPECT_EQ(scene.lights.size(), 2u);
  EXPECT_EQ(scene.lights[1].range, 4.0f);
}

TEST(SceneKeys, AKeyGivenTwiceIsRefusedAtEveryDepth) {
  const std::string twice = "is given twice in one object";
  struct Case {
    const char* where;
    std::string text, key;
  };
  const std::vector<Case> cases = {
      {"in a material (the second)", scene_text("", R"(, "shininess": 9)"), "shininess"},
      {"in a light (the second)", scene_text("", "", R"(, "intensity": [2, 2, 2])"), "intensity"},
      // After the nested objects have closed: the top level's keys are still its own.
      {"at the top level, after the lights", scene_text(R"(, "observer": [1, 1, 1])"), "observer"},
  };
  // An object where a number belongs is refused as such, in file order, before its keys
  // are read (the reader is one pass).
  EXPECT_EQ(refusal(scene_text("", "", "", R"([{"x": 1, "x": 2}, 0, 0])")),
            "s.json: lights[1].position[0] must be a number (got object)");
  for (const Case& c : cases) {
    const std::string message = refusal(c.text);
    EXPECT_EQ(message.rfind("s.json: ", 0), 0u) << c.where << ": " << message;
    EXPECT_NE(message.find("'" + c.key + "' " + twice), std::string::npos)
        << c.where << ": " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  // The same through load_scene: the file is named.
  const fs::path dir = fresh_temp_dir("scene_keys");
  const std::string file = (dir / "light.json").string();
  std::ofstream(file) << cases[1].text;
  try {
    load_scene(file);
    ADD_FAILURE() << "no error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(file + ": key 'intensity' " + twice),
              std::string::npos)
        << error.what();
  }
  fs::remove_all(dir);
}

// --- Tolerance skips ------------------------------------------------------------------------

TEST(ToleranceSkips, ColourPassesSwitchThemOff) {
  // With passes the materials' coefficients change per pixel, so the tolerance's bounds
  // do not hold: the image is that of tolerance 0, bit for bit, the same pairs evaluated.
  SyntheticOptions options;
  options.width = 96;
  options.height = 64;
  options.light_count = 256;
  options.floor_size = 50;
  options.light_range = 3;
  options.colour_passes = true;
  SceneAndGBuffer input = make_synthetic(options);
  auto shade = [&](double tolerance, ShadeStats& stats) {
    ShadeOptions shade_options;
    shade_options.tolerance = tolerance;
    shade_options.collect_stats = true;
    Image image;
    stats = shared_context().shade(input.gbuffer, input.scene, shade_options, image);
    return image;
  };
  for (const bool diffuse_only : {false, true}) {
    if (diffuse_only) input.scene.materials[0].specular_pass.clear();  // one kind of pass
    ShadeStats exact, skipping;
    const Image exact_image = shade(0, exact);
    const Image tolerant_image = shade(0.05, skipping);
    EXPECT_TRUE(tolerant_image.planes == exact_image.planes) << "diffuse only " << diffuse_only;
    EXPECT_EQ(skipping.pairs_evaluated, exact.pairs_evaluated) << "diffuse only " << diffuse_only;
  }
  // Without the passes, the same tolerance skips pairs: the case would show a skip.
  input.scene.materials[0].diffuse_pass.clear();
  ShadeStats exact, skipping;
  shade(0, exact);
  shade(0.05, skipping);
  EXPECT_LT(skipping.pairs_evaluated, exact.pairs_evaluated);
}

// A small floor (z = 0, facing +z, seen from far above) in a checker of three materials,
// under ranged lights whose range ends just below the floor (d/R from 0.85 to 0.97
// straight below each light), and one light under the floor that gives only ambient.
SceneAndGBuffer far_into_range_scene() {
  SceneAndGBuffer made;
  GBuffer& g = made.gbuffer;
  g = GBuffer(64, 64);
  for (std::size_t i = 0; i < g.pixel_count(); ++i) {
    const float x = float(i % 64) / 64 - 0.5f, y = float(i / 64) / 64 - 0.5f;
    g.set_pixel(i, {x, y, 0}, {0, 0, 1}, int32_t((i % 64 + i / 64) % 3));
  }
  Scene& scene = made.scene;
  scene.observer = {0, 0, 1000};
  scene.materials = {material({0.02f, 0.02f, 0.02f}, {0.6f, 0.5f, 0.4f}, {0, 0, 0}, 1),
                     material({0.02f, 0.02f, 0.02f}, {0, 0, 0}, {0.9f, 0.8f, 0.9f}, 1),
                     material({0.2f, 0.2f, 0.2f}, {0.3f, 0.3f, 0.3f}, {0, 0, 0}, 1)};
  std::uint32_t state = 7;
  auto next = [&] { return float((state = state * 1664525u + 1013904223u) >> 8) / 16777216.0f; };
  for (int m = 0; m < 48; ++m) {
    Light light;
    const float height = 0.1f + 0.3f * next();
    light.position = {next() - 0.5f, next() - 0.5f, height};
    light.intensity = {1, 0.8f + 0.2f * next(), 1};
    light.range = height / (0.85f + 0.12f * next());
    scene.lights.push_back(light);
  }
  Light below;
  below.position = {0, 0, -5};
  below.intensity = {10, 10, 10};
  scene.lights.push_back(below);
  return made;
}

// 256 equal lights above a floor, each one's direct part a 1/256 share of the ambient
// part, which every light feeds: any one of them alone is well within a tolerance of
// 0.01, all of them together are about a third of every pixel. The skipped lights' sum
// must stay within the tolerance: only a couple may be skipped, not all.
TEST(ToleranceSkips, ManySmallSkipsTogetherStayWithinTheTolerance) {
  const GBuffer floor = floor_facing_up(64, 64);
  Scene scene;
  scene.observer = {3, 3, 8};
  scene.materials = {material({0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f}, {0, 0, 0}, 1)};
  for (int m = 0; m < 256; ++m) {
    scene.lights.push_back({{float(m % 16) * 0.4f, float(m / 16) * 0.4f, 3}, {1, 1, 1}, 0});
  }
  const double tolerance = 0.01;
  ShadeOptions options;
  options.tolerance = tolerance;
  options.collect_stats = true;
  Image image;
  const ShadeStats stats = shared_context().shade(floor, scene, options, image);
  EXPECT_LT(stats.pairs_evaluated, stats.pairs_total) << "nothing skipped";
  EXPECT_GT(stats.pairs_evaluated, stats.pairs_total * 9 / 10) << "too much skipped";
  const ErrorStats error = compare_images(image, reference_shade(floor, scene));
  EXPECT_LE(error.max_relative, tolerance + relative_bound(Mode::precise));
}

TEST(ToleranceSkips, RangedLightsFarIntoTheirRangeStayWithinTheBoundAtEveryPixel) {
  const SceneAndGBuffer input = far_into_range_scene();
  const GBuffer& g = input.gbuffer;
  const ShadeStats exact = shade_stats(shared_context(), g, input.scene, {});
  for (const double tolerance : {0.003, 0.01, 0.03, 0.1}) {
    ShadeStats stats;
    ShadeOptions options;
    options.tolerance = tolerance;
    options.collect_stats = true;
    Image image;
    stats = shared_context().shade(g, input.scene, options, image);
    EXPECT_LT(stats.pairs_evaluated, exact.pairs_evaluated) << tolerance << ": nothing skipped";
    std::size_t beyond = 0, first = 0;
    double worst = 0;
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
      const ReferenceParts truth =
          reference_pixel({g.position_x[i], g.position_y[i], g.position_z[i]},
                          {g.normal_x[i], g.normal_y[i], g.normal_z[i]},
                          input.scene.materials[std::size_t(g.material[i])], input.scene);
      for (std::size_t c = 0; c < 3; ++c) {
        const double expected = truth.total()[c];
        const double relative = std::fabs(double(image.plane(c)[i]) - expected) / expected;
        if (relative > tolerance + relative_bound(Mode::precise) && beyond++ == 0) first = i;
        worst = std::max(worst, relative);
      }
    }
    EXPECT_EQ(beyond, 0u) << "tolerance " << tolerance << ": worst " << worst << ", first pixel ("
                          << first % 64 << ", " << first / 64 << ")";
  }
}

// --- Sequences ------------------------------------------------------------------------------

class SequenceFrames : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fresh_temp_dir(
        "sequence_frames_" +
        std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    for (const char* sub : {"in", "out", "single"}) fs::create_directories(dir_ / sub);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Frames 1 to `frames` of 80 x 45 pixels, a G-buffer and a scene each.
  void write_frames(int frames) const {
    for (int frame = 1; frame <= frames; ++frame) {
      SyntheticOptions options;
      options.width = 80;
      options.height = 45;
      options.light_count = 12;
      options.light_range = 8;
      options.seed = std::uint32_t(frame);
      options.floor_size = 20.0f + float(frame);
      const SceneAndGBuffer made = make_synthetic(options);
      save_gbuffer(made.gbuffer, frame_path(path("in/g_%04d.exr"), frame));
      save_scene(made.scene, frame_path(path("in/s_%04d.json"), frame));
    }
  }

  // Frames 1 to `last` of the files write_frames wrote, to out/o_%04d.exr.
  SequenceOptions numbered_frames(int last) const {
    SequenceOptions sequence;
    sequence.gbuffer_pattern = path("in/g_%04d.exr");
    sequence.scene_pattern = path("in/s_%04d.json");
    sequence.out_pattern = path("out/o_%04d.exr");
    sequence.first_frame = 1;
    sequence.last_frame = last;
    return sequence;
  }

  fs::path dir_;
};

TEST_F(SequenceFrames, OneGBufferWhoseLaterFramesNameColourPassesTheEarlierOnesDidNot) {
  // One G-buffer with DiffCol and GlossCol for every frame; frame 1 names no pass, frame
  // 2 DiffCol, frame 3 GlossCol, frame 4 both. Each output is its frame rendered alone.
  SyntheticOptions options;
  options.width = 80;
  options.height = 45;
  options.light_count = 12;
  options.colour_passes = true;
  const SceneAndGBuffer made = make_synthetic(options);
  save_gbuffer(made.gbuffer, path("in/g.exr"));
  const std::vector<std::pair<std::string, std::string>> passes = {
      {"", ""}, {"DiffCol", ""}, {"", "GlossCol"}, {"DiffCol", "GlossCol"}};
  for (int frame = 1; frame <= 4; ++frame) {
    Scene scene = made.scene;
    scene.materials[0].diffuse_pass = passes[std::size_t(frame - 1)].first;
    scene.materials[0].specular_pass = passes[std::size_t(frame - 1)].second;
    scene.lights[0].intensity[1] += 0.1f * float(frame);  // every frame its own
    save_scene(scene, frame_path(path("in/s_%04d.json"), frame));
  }
  SequenceOptions sequence;
  sequence.gbuffer_pattern = path("in/g.exr");
  sequence.scene_pattern = path("in/s_%04d.json");
  sequence.out_pattern = path("out/o_%04d.exr");
  sequence.first_frame = 1;
  sequence.last_frame = 4;
  DeviceGroup devices;
  render_sequence(devices, sequence);
  for (int frame = 1; frame <= 4; ++frame) {
    const Scene scene = load_scene(frame_path(sequence.scene_pattern, frame));
    const GBuffer gbuffer = load_gbuffer(path("in/g.exr"), {}, colour_passes_used(scene));
    const std::string single = frame_path(path("single/o_%04d.exr"), frame);
    save_image(shared_context().shade(gbuffer, scene), single);
    EXPECT_EQ(file_bytes(frame_path(sequence.out_pattern, frame)), file_bytes(single))
        << "frame " << frame;
  }
}

TEST_F(SequenceFrames, EachFrameReportsItsOwnStatistics) {
  // EXR frames are written in bands, PNG frames whole: each path hands on its own.
  write_frames(3);
  for (const std::string out : {"out/o_%04d.exr", "out/o_%04d.png"}) {
    SequenceOptions sequence = numbered_frames(3);
    sequence.out_pattern = path(out);
    sequence.shade.collect_stats = true;
    std::vector<ShadeStats> reported(4);
    sequence.frame_written = [&](int frame, const Image&, const ShadeStats& stats) {
      reported.at(std::size_t(frame)) = stats;
    };
    DeviceGroup devices;
    render_sequence(devices, sequence);
    for (int frame = 1; frame <= 3; ++frame) {
      const ShadeStats alone =
          shade_stats(shared_context(), load_gbuffer(frame_path(sequence.gbuffer_pattern, frame)),
                      load_scene(frame_path(sequence.scene_pattern, frame)), {});
      EXPECT_GT(alone.pairs_evaluated, 0u);
      EXPECT_EQ(reported[std::size_t(frame)].pairs_total, alone.pairs_total) << out << frame;
      EXPECT_EQ(reported[std::size_t(frame)].pairs_evaluated, alone.pairs_evaluated)
          << out << frame;
    }
  }
}

TEST_F(SequenceFrames, TheLimitsHoldForEveryFramesFiles) {
  write_frames(2);
  SequenceOptions sequence = numbered_frames(2);
  Limits pixels, lights;
  pixels.max_pixels = 80 * 45 - 1;
  lights.max_lights = 11;
  for (const auto& [limits, expected] : std::vector<std::pair<Limits, std::string>>{
           {pixels, "g_0001.exr: 80 x 45 is 3600 pixels, more than the limit of 3599"},
           {lights, "s_0001.json: lights: 12 is more than the limit of 11"}}) {
    sequence.limits = limits;
    DeviceGroup devices;
    try {
      render_sequence(devices, sequence);
      ADD_FAILURE() << "no error (expected " << expected << ")";
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
    EXPECT_TRUE(fs::is_empty(dir_ / "out")) << expected;
  }
}

// --- Statistics summed over bands -----------------------------------------------------------

SceneAndGBuffer ranged_frame(int width, int height) {
  SyntheticOptions options;
  options.width = width;
  options.height = height;
  options.light_count = 64;
  options.floor_size = 30;
  options.light_range = 4;
  return make_synthetic(options);
}

// The pairs of each band [first, first + rows) shaded alone, summed.
ShadeStats summed_band_stats(const GBuffer& gbuffer, const Scene& scene,
                             const std::vector<int>& band_rows) {
  ShadeStats sum;
  int first = 0;
  for (const int rows : band_rows) {
    if (rows == 0) continue;
    const ShadeStats band = shade_stats(shared_context(), gbuffer.rows(first, rows), scene, {});
    sum.pairs_total += band.pairs_total;
    sum.pairs_evaluated += band.pairs_evaluated;
    first += rows;
  }
  return sum;
}

TEST(BandStats, ADeviceGroupsPairsAreThoseOfItsBands) {
  const SceneAndGBuffer frame = ranged_frame(120, 77);
  const int device = shared_context().device().index;
  DeviceGroup group({device, device});
  ShadeOptions options;
  options.collect_stats = true;
  Image image;
  for (int run = 0; run < 2; ++run) {  // a second shade's statistics are its own
    const ShadeStats stats = group.shade(frame.gbuffer, frame.scene, options, image);
    const std::vector<int> rows = group.last_band_rows();
    ASSERT_GE(std::count_if(rows.begin(), rows.end(), [](int r) { return r > 0; }), 2);
    const ShadeStats expected = summed_band_stats(frame.gbuffer, frame.scene, rows);
    EXPECT_EQ(stats.pairs_total, expected.pairs_total) << "run " << run;
    EXPECT_EQ(stats.pairs_evaluated, expected.pairs_evaluated) << "run " << run;
    EXPECT_LT(stats.pairs_evaluated, stats.pairs_total);
  }
}

TEST(BandStats, BandedOutputsPairsAreThoseOfItsBands) {
  const SceneAndGBuffer frame = ranged_frame(96, 200);
  const fs::path dir = fresh_temp_dir("band_stats");
  DeviceGroup devices;
  ShadeStats stats;
  ShadeOptions options;
  options.collect_stats = true;
  stats =
      shade_to_exr(devices, frame.gbuffer, frame.scene, options, (dir / "o.exr").string(), {}, 64);
  EXPECT_EQ(stats.bands, 4);
  const ShadeStats expected = summed_band_stats(frame.gbuffer, frame.scene, {64, 64, 64, 8});
  EXPECT_EQ(stats.pairs_total, expected.pairs_total);
  EXPECT_EQ(stats.pairs_evaluated, expected.pairs_evaluated);
  fs::remove_all(dir);
}

// --- The tool's frames ----------------------------------------------------------------------

class ToolFrames : public SequenceFrames {
 protected:
  ToolResult tool(const std::string& arguments) const {
    return run_tool(arguments, dir_ / "single");  // stdout and stderr captured there
  }
  std::string inputs() const {
    return " --gbuffer " + path("in/g_%04d.exr") + " --scene " + path("in/s_%04d.json");
  }
};

TEST_F(ToolFrames, AnOutputNamingALaterFramesInputIsRefusedBeforeAnyFrameIsWritten) {
  // One G-buffer for both frames, g_0002.exr: frame 2's output pattern names it.
  write_frames(2);
  fs::remove(path("in/g_0001.exr"));
  const auto before = snapshot(dir_ / "in");
  const ToolResult result =
      tool("render --gbuffer " + path("in/g_0002.exr") + " --scene " + path("in/s_0001.json") +
           " --out " + path("in/g_%04d.exr") + " --frames 1-2");
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_NE(result.err.find("g_0002.exr: the output path is also an input"), std::string::npos)
      << result.err;
  EXPECT_EQ(snapshot(dir_ / "in"), before) << "an input was overwritten or a frame written";
}

TEST_F(ToolFrames, TheLimitsHoldForEveryFrame) {
  write_frames(2);
  for (const auto& [option, expected] : std::vector<std::pair<std::string, std::string>>{
           {" --max-pixels 3599", "g_0001.exr: 80 x 45 is 3600 pixels"},
           {" --max-lights 11", "s_0001.json: lights: 12 is more than the limit of 11"}}) {
    const ToolResult result =
        tool("render" + inputs() + " --out " + path("out/o_%04d.exr") + " --frames 1-2" + option);
    EXPECT_EQ(result.exit_code, 1) << option;
    EXPECT_NE(result.err.find(expected), std::string::npos) << result.err;
    EXPECT_TRUE(fs::is_empty(dir_ / "out")) << option;
  }
}

TEST_F(ToolFrames, EveryFrameIsShadedWithTheToleranceAndReportsItsOwnPairs) {
  write_frames(2);
  const ToolResult result = tool("render" + inputs() + " --out " + path("out/o_%04d.exr") +
                                 " --frames 1-2 --tolerance 0.05 --stats");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  for (int frame = 1; frame <= 2; ++frame) {
    const GBuffer gbuffer = load_gbuffer(frame_path(path("in/g_%04d.exr"), frame));
    const Scene scene = load_scene(frame_path(path("in/s_%04d.json"), frame));
    ShadeStats exact, stats;
    ShadeOptions options;
    options.collect_stats = true;
    Image exact_image;
    exact = shared_context().shade(gbuffer, scene, options, exact_image);
    options.tolerance = 0.05;
    Image image;
    stats = shared_context().shade(gbuffer, scene, options, image);
    ASSERT_LT(stats.pairs_evaluated, exact.pairs_evaluated) << "the tolerance skips nothing";
    const std::string single = frame_path(path("single/o_%04d.exr"), frame);
    save_image(image, single);
    EXPECT_EQ(file_bytes(frame_path(path("out/o_%04d.exr"), frame)), file_bytes(single)) << frame;
    const std::string line = "frame " + std::to_string(frame) + ": pixel-light pairs evaluated: " +
                             std::to_string(stats.pairs_evaluated) + " of " +
                             std::to_string(stats.pairs_total);
    EXPECT_NE(result.err.find(line), std::string::npos) << line << "\n" << result.err;
  }
}

}  // namespace
}  // namespace phongcl::testing
