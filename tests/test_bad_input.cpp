// Hardening (docs/hardening.md): every bad input to the tool ends in exit code 1 and one line on
// stderr that names the file and the problem, creates no file and leaves every input as it
// was; the same limits and checks hold in the library.
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Incompressible G-buffer content, so that a truncated file lacks pixel data.
GBuffer noise_gbuffer(int width, int height) {
  GBuffer g(width, height);
  uint32_t state = 12345;
  auto next = [&] { return float((state = state * 1664525u + 1013904223u) >> 8) / 16777216.0f; };
  for (std::size_t i = 0; i < g.pixel_count(); ++i) {
    g.set_pixel(i, {next(), next(), next()}, {next(), next(), next() + 0.1f});
  }
  return g;
}

void write_exr(const std::string& file, int width, int height,
               const std::vector<std::string>& channels) {
  auto out = OIIO::ImageOutput::create(file);
  ASSERT_TRUE(out) << OIIO::geterror();
  OIIO::ImageSpec spec(width, height, int(channels.size()), OIIO::TypeDesc::FLOAT);
  spec.channelnames = channels;
  spec.alpha_channel = -1;
  const std::vector<float> pixels(std::size_t(width * height) * channels.size(), 0.5f);
  ASSERT_TRUE(out->open(file, spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

// Root reads a file whatever its mode, so where the tests run as root the tests of
// unreadable files run the tool as the user nobody (setpriv, from util-linux); "" where
// they already run without root's powers.
std::string unprivileged_user() {
  return ::geteuid() == 0 ? "HOME=/tmp setpriv --reuid=nobody --regid=nogroup --clear-groups" : "";
}

// Whether the tool can be started with that prefix (nobody must be able to reach the build
// directory: not so under a private home directory).
bool tool_runs_as(const std::string& prefix) {
  return prefix.empty() ||
         std::system((prefix + " test -x " + PHONGCL_TOOL_PATH + " 2>/dev/null").c_str()) == 0;
}

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    for (char& c : name) c = c == '/' ? '_' : c;
    const fs::path root = fs::temp_directory_path() /
                          ("phongcl_bad_input_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(root);
    dir_ = root / "files";
    capture_ = root / "capture";
    fs::create_directories(dir_);
    fs::create_directories(capture_);
    const SceneAndGBuffer demo = make_demo(64, 30);  // materials 0 to 9
    save_gbuffer(demo.gbuffer, path("g.exr"));
    save_scene(demo.scene, path("s.json"));
  }
  void TearDown() override {
    fs::permissions(dir_, fs::perms::all, fs::perm_options::add);
    fs::remove_all(dir_.parent_path());
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string write_text(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }

  // The demo scene with one change, written as `name`. `edit` may set a value to the string
  // "@RAW@" to have `raw` written there verbatim (for text that JSON cannot hold, e.g. NaN).
  std::string write_scene(const std::string& name, const std::function<void(json&)>& edit,
                          const std::string& raw = "") const {
    json scene = json::parse(file_bytes(path("s.json")));
    edit(scene);
    std::string text = scene.dump(2);
    const std::size_t at = text.find("\"@RAW@\"");
    if (at != std::string::npos) text.replace(at, 7, raw);
    return write_text(name, text);
  }

  std::string render(const std::string& gbuffer, const std::string& scene,
                     const std::string& out = "out.exr") const {
    return "render --gbuffer " + gbuffer + " --scene " + scene + " --out " + path(out);
  }

  // Exit code 1; exactly one line on stderr, containing `file` and `problem`; and the
  // directory of inputs exactly as before: no output, no temporary, every input unchanged.
  void expect_refused(const std::string& arguments, const std::string& file,
                      const std::string& problem, const std::string& env = "") const {
    const auto before = snapshot(dir_);
    const ToolResult result = run_tool(arguments, capture_, env);
    RecordProperty("stderr", result.err);  // in --gtest_output=xml, for review
    EXPECT_EQ(result.exit_code, 1) << arguments << "\n" << result.err;
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_EQ(result.err.rfind("phongcl: ", 0), 0u) << result.err;
    EXPECT_NE(result.err.find(file), std::string::npos) << "no '" << file << "' in " << result.err;
    EXPECT_NE(result.err.find(problem), std::string::npos)
        << "no '" << problem << "' in " << result.err;
    EXPECT_TRUE(snapshot(dir_) == before) << "the run changed the files of: " << arguments;
  }

  fs::path dir_, capture_;
};

// --- G-buffer ---------------------------------------------------------------------------------

TEST_F(BadInput, MissingGBuffer) {
  expect_refused(render(path("nope.exr"), path("s.json")), "nope.exr", "does not exist");
}

TEST_F(BadInput, UnreadableGBuffer) {
  const std::string user = unprivileged_user();
  if (!tool_runs_as(user)) GTEST_SKIP() << "the user nobody cannot reach the tool here";
  fs::permissions(path("g.exr"), fs::perms::none);
  expect_refused(render(path("g.exr"), path("s.json")), "g.exr", "cannot read image", user);
}

TEST_F(BadInput, GBufferThatIsADirectory) {
  fs::create_directory(path("dir.exr"));
  expect_refused(render(path("dir.exr"), path("s.json")), "dir.exr", "cannot read image");
}

TEST_F(BadInput, TruncatedGBuffer) {
  save_gbuffer(noise_gbuffer(64, 64), path("t.exr"));
  fs::resize_file(path("t.exr"), fs::file_size(path("t.exr")) / 2);
  expect_refused(render(path("t.exr"), path("s.json")), "t.exr", "cannot read pixels");
}

TEST_F(BadInput, GBufferCutInsideItsHeader) {
  save_gbuffer(noise_gbuffer(8, 8), path("t.exr"));
  fs::resize_file(path("t.exr"), 100);
  expect_refused(render(path("t.exr"), path("s.json")), "t.exr", "corrupt OpenEXR header");
}

TEST_F(BadInput, EmptyGBufferFile) {
  write_text("empty.exr", "");
  expect_refused(render(path("empty.exr"), path("s.json")), "empty.exr", "cannot read image");
}

TEST_F(BadInput, GBufferThatIsNotAnImage) {
  write_text("text.exr", "this is not an image\n");
  expect_refused(render(path("text.exr"), path("s.json")), "text.exr", "cannot read image");
}

// G-buffers are OpenEXR only: no other OpenImageIO reader ever sees the bytes.
TEST_F(BadInput, GBufferThatIsAPng) {
  Image picture;
  picture.width = 4;
  picture.height = 2;
  picture.channels = {"R", "G", "B"};
  picture.planes.assign(3 * 8, 0.5f);
  save_image(picture, path("picture.png"));
  expect_refused(render(path("picture.png"), path("s.json")), "picture.png",
                 "is not an OpenEXR file");
}

TEST_F(BadInput, MissingPositionChannels) {
  write_exr(path("np.exr"), 4, 2, {"R", "G", "B", "N.X", "N.Y", "N.Z"});
  expect_refused(render(path("np.exr"), path("s.json")), "np.exr", "no position channels");
}

TEST_F(BadInput, MissingNormalChannels) {
  write_exr(path("nn.exr"), 4, 2, {"P.X", "P.Y", "P.Z"});
  expect_refused(render(path("nn.exr"), path("s.json")), "nn.exr", "no normal channels");
}

TEST_F(BadInput, IncompleteNormalChannels) {
  write_exr(path("in.exr"), 4, 2, {"P.X", "P.Y", "P.Z", "N.X", "N.Z"});
  expect_refused(render(path("in.exr"), path("s.json")), "in.exr",
                 "incomplete normal channels 'N.*' (no Y channel)");
}

TEST_F(BadInput, MaterialIndexOutOfRange) {
  write_scene("few.json", [](json& s) {
    s["materials"] = json::array({s["materials"][0], s["materials"][1]});
  });
  expect_refused(render(path("g.exr"), path("few.json")), "g.exr", "but the scene has 2 materials");
}

TEST_F(BadInput, MissingColourPass) {
  write_scene("passes.json", [](json& s) { s["materials"][1]["diffuse_pass"] = "DiffCol"; });
  expect_refused(render(path("g.exr"), path("passes.json")), "g.exr",
                 "no colour pass 'DiffCol' (channels DiffCol.R/G/B or <layer>.DiffCol.R/G/B)");
}

TEST_F(BadInput, BadLightTypeValuesNameTheLightAndTheKey) {
  const std::pair<std::function<void(json&)>, const char*> cases[] = {
      {[](json& s) {
         s["lights"][0] = {
             {"type", "directional"}, {"direction", {0, 0, 0}}, {"intensity", {1, 1, 1}}};
       },
       "lights[0].direction must not be zero"},
      {[](json& s) {
         s["lights"][0]["type"] = "directional";  // keeps its position
         s["lights"][0]["direction"] = {0, -1, 0};
       },
       "lights[0].position is not allowed on a directional light"},
      {[](json& s) {
         s["lights"][0]["type"] = "spot";
         s["lights"][0]["direction"] = {0, -1, 0};
         s["lights"][0]["inner_cone_angle"] = 0.6;
         s["lights"][0]["outer_cone_angle"] = 0.5;
       },
       "lights[0].outer_cone_angle must be greater than inner_cone_angle"},
      {[](json& s) {
         s["lights"][0]["attenuation"] = {0, 0, 0};
       },
       "lights[0].attenuation must not be all 0"},
      {[](json& s) {
         s["lights"][0]["attenuation"] = {1, -0.5, 0};
       },
       "lights[0].attenuation must be >= 0"},
  };
  int k = 0;
  for (const auto& [edit, problem] : cases) {
    const std::string name = "light" + std::to_string(k++) + ".json";
    write_scene(name, edit);
    expect_refused(render(path("g.exr"), path(name)), name, problem);
  }
}

TEST_F(BadInput, GBufferBeyondMaxPixels) {
  expect_refused(render(path("g.exr"), path("s.json")) + " --max-pixels 1000", "g.exr",
                 "64 x 30 is 1920 pixels, more than the limit of 1000 (max pixels)");
}

TEST_F(BadInput, GBufferBeyondMaxWidth) {
  expect_refused(render(path("g.exr"), path("s.json")) + " --max-width 63", "g.exr",
                 "64 x 30 pixels is beyond the limit of 63 x 65536");
}

TEST_F(BadInput, GBufferBeyondMaxHeight) {
  expect_refused(render(path("g.exr"), path("s.json")) + " --max-height 29", "g.exr",
                 "beyond the limit of 65536 x 29");
}

// --- Scene ------------------------------------------------------------------------------------

TEST_F(BadInput, MissingScene) {
  expect_refused(render(path("g.exr"), path("none.json")), "none.json", "cannot open");
}

TEST_F(BadInput, UnreadableScene) {
  const std::string user = unprivileged_user();
  if (!tool_runs_as(user)) GTEST_SKIP() << "the user nobody cannot reach the tool here";
  fs::permissions(path("s.json"), fs::perms::none);
  expect_refused(render(path("g.exr"), path("s.json")), "s.json", "cannot open", user);
}

TEST_F(BadInput, SceneThatIsADirectory) {
  fs::create_directory(path("dir.json"));
  expect_refused(render(path("g.exr"), path("dir.json")), "dir.json", "is a directory");
}

TEST_F(BadInput, SceneWithAKeyGivenTwiceIsRefused) {
  write_text("twice.json", file_bytes(path("s.json")).replace(1, 0, "\"observer\": [1, 2, 3], "));
  expect_refused(render(path("g.exr"), path("twice.json")), "twice.json",
                 "key 'observer' is given twice in one object");
}

TEST_F(BadInput, SceneThatIsNotJson) {
  write_text("bad.json", "{ \"observer\": [0, 0, ");
  expect_refused(render(path("g.exr"), path("bad.json")), "bad.json", "not valid JSON");
}

TEST_F(BadInput, EmptyScene) {
  write_text("empty.json", "");
  expect_refused(render(path("g.exr"), path("empty.json")), "empty.json", "not valid JSON");
}

TEST_F(BadInput, SceneWithoutObserver) {
  write_scene("x.json", [](json& s) { s.erase("observer"); });
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "missing required key 'observer'");
}

TEST_F(BadInput, SceneWithUnknownKey) {
  write_scene("x.json", [](json& s) { s["lights"][0]["colour"] = json::array({1, 1, 1}); });
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "unknown key 'colour' in lights[0]");
}

TEST_F(BadInput, SceneVectorTooShort) {
  write_scene("x.json", [](json& s) { s["observer"] = json::array({0, 0}); });
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "observer must be an array of 3 numbers (got an array of 2)");
}

TEST_F(BadInput, SceneVectorTooLong) {
  write_scene("x.json", [](json& s) { s["lights"][0]["position"].push_back(1); });
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "lights[0].position must be an array of 3 numbers (got an array of 4)");
}

TEST_F(BadInput, NegativeIntensity) {
  write_scene("x.json", [](json& s) { s["lights"][0]["intensity"][2] = -0.5; });
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "lights[0].intensity must be >= 0");
}

TEST_F(BadInput, NegativeShininess) {
  write_scene("x.json", [](json& s) { s["materials"][3]["shininess"] = -1; });
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "materials[3].shininess must be >= 0");
}

TEST_F(BadInput, ValueOfTheWrongType) {
  write_scene("x.json", [](json& s) { s["materials"][0]["diffuse"][1] = "0.5"; });
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "materials[0].diffuse[1] must be a number (got string)");
}

TEST_F(BadInput, ArrayWhereAnObjectBelongs) {
  write_scene("x.json", [](json& s) { s["lights"] = json::object(); });
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "lights must be an array (got object)");
}

TEST_F(BadInput, NaNLiteral) {
  write_scene(
      "x.json", [](json& s) { s["observer"][0] = "@RAW@"; }, "NaN");
  expect_refused(render(path("g.exr"), path("x.json")), "x.json", "not valid JSON");
}

TEST_F(BadInput, NumberBeyondDouble) {
  write_scene(
      "x.json", [](json& s) { s["lights"][0]["position"][1] = "@RAW@"; }, "1e999");
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "number overflow parsing '1e999'");
}

TEST_F(BadInput, NumberBeyondFloat) {
  write_scene(
      "x.json", [](json& s) { s["materials"][0]["shininess"] = "@RAW@"; }, "1e39");
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "materials[0].shininess must be finite (got inf)");
}

TEST_F(BadInput, NullNumber) {
  write_scene("x.json", [](json& s) { s["background"] = json::array({0, nullptr, 0}); });
  expect_refused(render(path("g.exr"), path("x.json")), "x.json",
                 "background[1] must be a number (got null");
}

// A 100,000-digit number or bytes that are not UTF-8 are not echoed in full (a terminal
// would show the bytes or scroll through the digits).
TEST_F(BadInput, EchoedBytesAndNumbersAreCapped) {
  write_text("long.json", "{\"observer\": [1" + std::string(100000, '0') + ", 0, 0]}");
  const ToolResult result = run_tool(render(path("g.exr"), path("long.json")), capture_);
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_LT(result.err.size(), 1200u) << result.err.size();
  EXPECT_NE(result.err.find("long.json"), std::string::npos) << result.err;
  write_text("bytes.json", "{\"observer\xff\x1b[2J\": [0, 0, 0]}");
  const ToolResult bytes = run_tool(render(path("g.exr"), path("bytes.json")), capture_);
  EXPECT_EQ(bytes.exit_code, 1);
  EXPECT_NE(bytes.err.find("bytes.json"), std::string::npos) << bytes.err;
  EXPECT_EQ(bytes.err.find('\x1b'), std::string::npos) << bytes.err;
  EXPECT_EQ(bytes.err.find('\xff'), std::string::npos) << bytes.err;
}

TEST_F(BadInput, SceneBeyondMaxLights) {
  expect_refused(render(path("g.exr"), path("s.json")) + " --max-lights 0", "s.json",
                 "lights: 1 is more than the limit of 0 (max lights)");
}

TEST_F(BadInput, SceneBeyondMaxMaterials) {
  expect_refused(render(path("g.exr"), path("s.json")) + " --max-materials 9", "s.json",
                 "materials: 10 is more than the limit of 9 (max materials)");
}

TEST_F(BadInput, SceneBeyondMaxSceneBytes) {
  expect_refused(render(path("g.exr"), path("s.json")) + " --max-scene-bytes 100", "s.json",
                 "the scene is more than 100 bytes long (max scene bytes)");
}

// --- Command line and outputs -----------------------------------------------------------------

TEST_F(BadInput, UnknownMode) {
  expect_refused(render(path("g.exr"), path("s.json")) + " --mode turbo", "turbo", "unknown mode");
}

TEST_F(BadInput, OutputDirectoryThatDoesNotExist) {
  expect_refused(render(path("g.exr"), path("s.json"), "missing/out.exr"), "missing/out.exr",
                 "output directory");
}

TEST_F(BadInput, OutputThatIsAFileInsteadOfADirectory) {
  expect_refused(render(path("g.exr"), path("s.json"), "s.json/out.exr"), "s.json/out.exr",
                 "is not a directory");
}

TEST_F(BadInput, OutputEqualToTheGBuffer) {
  expect_refused(render(path("g.exr"), path("s.json"), "g.exr"), "g.exr",
                 "the output path is also an input");
}

TEST_F(BadInput, OutputEqualToTheScene) {
  expect_refused(render(path("g.exr"), path("s.json"), "s.json"), "s.json",
                 "the output path is also an input");
}

TEST_F(BadInput, OutputEqualToAnInputSpelledDifferently) {
  expect_refused(render(path("g.exr"), path("s.json"), "./sub/../g.exr"), "g.exr",
                 "the output path is also an input");
}

// "The same file" is the same file on disk: through a symbolic or a hard link too.
TEST_F(BadInput, OutputThatIsALinkToAnInput) {
  fs::create_symlink(path("s.json"), path("link.exr"));
  expect_refused(render(path("g.exr"), path("s.json"), "link.exr"), "link.exr",
                 "the output path is also an input (" + path("s.json") + ")");
  fs::create_hard_link(path("g.exr"), path("hard.exr"));
  expect_refused(render(path("g.exr"), path("s.json"), "hard.exr"), "hard.exr",
                 "the output path is also an input (" + path("g.exr") + ")");
}

// A derived output, the heat map <out>.lightcount.png, is an output too.
TEST_F(BadInput, HeatMapThatIsAnInput) {
  fs::copy_file(path("g.exr"), path("o.exr.lightcount.png"));
  expect_refused(
      render(path("o.exr.lightcount.png"), path("s.json"), "o.exr") + " --aov lightcount",
      "o.exr.lightcount.png", "the output path is also an input");
  fs::copy_file(path("s.json"), path("p.exr.lightcount.png"));
  expect_refused(render(path("g.exr"), path("p.exr.lightcount.png"), "p.exr") + " --aov all",
                 "p.exr.lightcount.png", "the output path is also an input");
}

// Every output against every frame's inputs, before any frame is written: frame 1's output
// g_11.exr is frame 11's G-buffer.
TEST_F(BadInput, FrameOutputThatIsAnotherFramesInput) {
  for (int frame = 1; frame <= 11; ++frame) {
    fs::copy_file(path("g.exr"), path("g_" + std::to_string(frame) + ".exr"));
  }
  expect_refused("render --gbuffer " + path("g_%d.exr") + " --scene " + path("s.json") + " --out " +
                     path("g_1%d.exr") + " --frames 1-11",
                 "g_11.exr", "the output path is also an input (" + path("g_11.exr") + ")");
}

TEST_F(BadInput, UnsupportedOutputFormat) {
  expect_refused(render(path("g.exr"), path("s.json"), "out.bmp"), "out.bmp",
                 "unsupported output format");
}

TEST_F(BadInput, BenchWithATruncatedGBuffer) {
  save_gbuffer(noise_gbuffer(64, 64), path("t.exr"));
  fs::resize_file(path("t.exr"), fs::file_size(path("t.exr")) / 2);
  expect_refused("bench --gbuffer " + path("t.exr") + " --scene " + path("s.json"), "t.exr",
                 "cannot read pixels");
}

// --- The same limits in the library -----------------------------------------------------------

// Runs `f` and returns the message of the phongcl::Error it throws ("" if none).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST_F(BadInput, LibraryGBufferLimits) {
  Limits limits;
  EXPECT_NO_THROW(load_gbuffer(path("g.exr"), limits));
  limits.max_pixels = 64 * 30 - 1;
  EXPECT_NE(error_of([&] { load_gbuffer(path("g.exr"), limits); }).find("(max pixels)"),
            std::string::npos);
  limits.max_pixels = 64 * 30;
  EXPECT_NO_THROW(load_gbuffer(path("g.exr"), limits));
}

TEST_F(BadInput, LibrarySceneLimits) {
  const std::string text = file_bytes(path("s.json"));
  Limits limits;
  limits.max_lights = load_scene(path("s.json")).lights.size();
  EXPECT_NO_THROW(parse_scene(text, "s", limits));
  limits.max_lights -= 1;
  EXPECT_NE(error_of([&] { parse_scene(text, "s", limits); }).find("s: "), std::string::npos);
  limits = Limits{};
  limits.max_scene_bytes = text.size();
  EXPECT_NO_THROW(load_scene(path("s.json"), limits));
  limits.max_scene_bytes = text.size() - 1;
  EXPECT_NE(error_of([&] { load_scene(path("s.json"), limits); }).find("max scene bytes"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_scene(text, "s", limits); }).find("max scene bytes"),
            std::string::npos);
}

// Overwrites the 4-byte value at `offset` bytes after the first `marker` in `bytes`.
void patch_int32(std::string& bytes, const std::string& marker, std::size_t offset, int32_t value) {
  const std::size_t at = bytes.find(marker);
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at + marker.size() + offset, sizeof value,
                std::string(reinterpret_cast<const char*>(&value), sizeof value));
}

TEST_F(BadInput, HugeHeaderIsRefusedBeforeAllocating) {
  // A valid 64 x 4097 G-buffer whose header's data window is widened to 65536 x 4097: the
  // file opens (its chunk table depends on the height only) but has no pixels for the new
  // width, and is refused from the header, under the default limits, before reading any.
  save_gbuffer(GBuffer(64, 4097), path("huge.exr"));
  std::string bytes = file_bytes(path("huge.exr"));
  // After the size: xMin yMin xMax yMax, little-endian; xMax 63 becomes 65535.
  patch_int32(bytes, std::string("dataWindow\0box2i\0", 17), 4 + 8, 65535);
  write_text("huge.exr", bytes);
  const std::string message = error_of([&] { load_gbuffer(path("huge.exr")); });
  EXPECT_NE(message.find("huge.exr: 65536 x 4097 is 268500992 pixels, more than the limit of " +
                         std::to_string(Limits{}.max_pixels) + " (max pixels)"),
            std::string::npos)
      << message;
  expect_refused(render(path("huge.exr"), path("s.json")), "huge.exr", "(max pixels)");
}

TEST_F(BadInput, HeaderAttributeLongerThanTheFileIsRefused) {
  // Found by fuzz_gbuffer: a 936-byte file whose header declares a 1.8 GB string attribute
  // made OpenEXR allocate it before noticing the file was short. The declared sizes are now
  // checked against the file first. (The fuzzer's input is in tests/fuzz/corpus/gbuffer/.)
  std::string bytes = file_bytes(path("g.exr"));
  patch_int32(bytes, std::string("compression\0compression\0", 24), 0, 0x70000000);
  write_text("long.exr", bytes);
  const std::string message = error_of([&] { load_gbuffer(path("long.exr")); });
  EXPECT_NE(message.find("long.exr: corrupt OpenEXR header (attribute 'compression' claims "
                         "1879048192 bytes"),
            std::string::npos)
      << message;
  expect_refused(render(path("long.exr"), path("s.json")), "long.exr", "corrupt OpenEXR header");
}

TEST_F(BadInput, ChannelListShorterThanDeclaredIsRefused) {
  // Found by fuzz_gbuffer (tests/fuzz/corpus/gbuffer/regression_chlist_size.exr): OpenEXR reads
  // a channel list up to its end marker whatever size the header declares, so after a wrong
  // size its reading and the declared sizes part ways, and it allocated a "string" of 1.8 GB.
  std::string bytes = file_bytes(path("g.exr"));
  patch_int32(bytes, std::string("channels\0chlist\0", 16), 0, 40);
  write_text("chlist.exr", bytes);
  const std::string message = error_of([&] { load_gbuffer(path("chlist.exr")); });
  EXPECT_NE(message.find("chlist.exr: corrupt OpenEXR header (attribute 'channels' of type chlist "
                         "is 40 bytes long but its channel"),
            std::string::npos)
      << message;
}

TEST_F(BadInput, UnknownChannelPixelTypeIsRefused) {
  // Found by fuzz_gbuffer (tests/fuzz/corpus/gbuffer/regression_pixel_type.exr): OpenImageIO
  // aborts the process on a channel whose pixel type is not UINT, HALF or FLOAT.
  std::string bytes = file_bytes(path("g.exr"));
  // The size, then the first channel's name ("N.X": channels are stored sorted), then its type.
  patch_int32(bytes, std::string("channels\0chlist\0", 16), 4 + 4, 7);
  write_text("type.exr", bytes);
  const std::string message = error_of([&] { load_gbuffer(path("type.exr")); });
  EXPECT_NE(message.find("type.exr: corrupt OpenEXR header (channel 'N.X' has the unknown pixel "
                         "type 7)"),
            std::string::npos)
      << message;
  expect_refused(render(path("type.exr"), path("s.json")), "type.exr", "unknown pixel type");
}

TEST_F(BadInput, FixedSizeAttributeOfAnotherSizeIsRefused) {
  std::string bytes = file_bytes(path("g.exr"));
  patch_int32(bytes, std::string("compression\0compression\0", 24), 0, 5);
  write_text("fixed.exr", bytes);
  const std::string message = error_of([&] { load_gbuffer(path("fixed.exr")); });
  EXPECT_NE(message.find("fixed.exr: corrupt OpenEXR header (attribute 'compression' of type "
                         "compression is 5 bytes long but that type is 1)"),
            std::string::npos)
      << message;
}

TEST_F(BadInput, MoreChunksThanTheFileCanHoldIsRefused) {
  // A one-pixel G-buffer (a few hundred bytes) whose data window is made 1 x 65536, within every
  // limit: OpenEXR would allocate a chunk offset table for 65536 rows from the header alone.
  save_gbuffer(GBuffer(1, 1), path("tall.exr"));
  std::string bytes = file_bytes(path("tall.exr"));
  ASSERT_LT(bytes.size(), 2048u);
  patch_int32(bytes, std::string("dataWindow\0box2i\0", 17), 4 + 12, 65535);  // yMax
  write_text("tall.exr", bytes);
  const std::string message = error_of([&] { load_gbuffer(path("tall.exr")); });
  EXPECT_NE(message.find("tall.exr: corrupt OpenEXR file (its headers describe "),
            std::string::npos)
      << message;
  expect_refused(render(path("tall.exr"), path("s.json")), "tall.exr", "corrupt OpenEXR file");
}

}  // namespace
}  // namespace phongcl::testing
