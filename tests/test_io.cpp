// Files: scene JSON, G-buffer EXR, output images (docs/formats.md), and the value types.

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <phongcl/error.hpp>
#include <phongcl/io.hpp>
#include <phongcl/scenes.hpp>
#include <phongcl/types.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

// A fresh directory per test, removed afterwards.
class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    dir_ =
        fs::temp_directory_path() / ("phongcl_test_io_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string write_text(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }

  // Names of the entries of the test directory.
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) names.push_back(entry.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

  fs::path dir_;
};

// Runs `f`, expects a phongcl::Error whose message is one line, names `file` and contains
// `expected`; returns the message.
std::string expect_error(const std::function<void()>& f, const std::string& file,
                         const std::string& expected) {
  try {
    f();
  } catch (const phongcl::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(file), std::string::npos) << message;
    EXPECT_NE(message.find(expected), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_EQ(e.code(), 0);
    return message;
  }
  ADD_FAILURE() << "no phongcl::Error thrown (expected '" << expected << "')";
  return {};
}

// Writes a single-part float EXR with the given channel names and interleaved pixels.
void write_exr(const std::string& file, int width, int height,
               const std::vector<std::string>& channels, const std::vector<float>& pixels) {
  auto out = OIIO::ImageOutput::create(file);
  ASSERT_TRUE(out) << OIIO::geterror();
  OIIO::ImageSpec spec(width, height, int(channels.size()), OIIO::TypeDesc::FLOAT);
  spec.channelnames = channels;
  spec.alpha_channel = -1;
  ASSERT_TRUE(out->open(file, spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

// Compares floats treating NaN as equal to NaN.
bool same(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void expect_same_planes(const std::vector<float>& a, const std::vector<float>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(same(a[i], b[i])) << i << ": " << a[i] << " vs " << b[i];
  }
}

void expect_same_gbuffer(const phongcl::GBuffer& a, const phongcl::GBuffer& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  expect_same_planes(a.position_x, b.position_x);
  expect_same_planes(a.position_y, b.position_y);
  expect_same_planes(a.position_z, b.position_z);
  expect_same_planes(a.normal_x, b.normal_x);
  expect_same_planes(a.normal_y, b.normal_y);
  expect_same_planes(a.normal_z, b.normal_z);
  EXPECT_EQ(a.material, b.material);
}

// Reads an 8-bit image back as interleaved bytes.
std::vector<uint8_t> read_uint8(const std::string& file, int* channels) {
  auto in = OIIO::ImageInput::open(file);
  EXPECT_TRUE(in) << OIIO::geterror();
  if (!in) return {};
  const OIIO::ImageSpec& spec = in->spec();
  *channels = spec.nchannels;
  std::vector<uint8_t> pixels(std::size_t(spec.width) * std::size_t(spec.height) *
                              std::size_t(spec.nchannels));
  EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, pixels.data()));
  return pixels;
}

phongcl::Image rgb_image(int width, int height, const std::vector<float>& r,
                         const std::vector<float>& g, const std::vector<float>& b) {
  phongcl::Image image;
  image.width = width;
  image.height = height;
  image.channels = {"R", "G", "B"};
  for (const auto* plane : {&r, &g, &b}) {
    image.planes.insert(image.planes.end(), plane->begin(), plane->end());
  }
  return image;
}

// --- Value types ------------------------------------------------------------------------------

TEST(Types, ModeNames) {
  for (phongcl::Mode mode :
       {phongcl::Mode::reference, phongcl::Mode::precise, phongcl::Mode::fast}) {
    EXPECT_EQ(phongcl::parse_mode(phongcl::to_string(mode)), mode);
  }
  try {
    phongcl::parse_mode("x");
    FAIL() << "no error";
  } catch (const phongcl::Error& e) {
    EXPECT_STREQ(e.what(), "unknown mode 'x' (expected reference, precise or fast)");
  }
}

TEST(Types, NewGBufferIsBackgroundAndMaterialPlaneIsLazy) {
  phongcl::GBuffer g(3, 2);
  ASSERT_EQ(g.pixel_count(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_TRUE(std::isnan(g.position_x[i]) && std::isnan(g.position_y[i]) &&
                std::isnan(g.position_z[i]));
    EXPECT_EQ(g.normal_x[i], 0.0f);
    EXPECT_EQ(g.normal_y[i], 0.0f);
    EXPECT_EQ(g.normal_z[i], 0.0f);
  }
  EXPECT_TRUE(g.material.empty());
  g.set_pixel(1, {1, 2, 3}, {0, 0, 1});
  EXPECT_TRUE(g.material.empty());  // material 0 needs no plane
  EXPECT_EQ(g.position_y[1], 2.0f);
  EXPECT_EQ(g.normal_z[1], 1.0f);
  g.set_pixel(4, {1, 2, 3}, {0, 1, 0}, 2);
  EXPECT_EQ(g.material, (std::vector<int32_t>{0, 0, 0, 0, 2, 0}));
  g.set_pixel(4, {1, 2, 3}, {0, 1, 0}, 0);  // once the plane exists, zeros are stored too
  EXPECT_EQ(g.material, (std::vector<int32_t>(6, 0)));
  EXPECT_THROW(g.set_pixel(6, {0, 0, 0}, {0, 0, 1}), phongcl::Error);
}

// Messages echo their input, capped: bytes that are not printable UTF-8 as \\xNN, more
// than 40 digits cut to 20 and a count, the whole to 1000 bytes; UTF-8 names stay as
// they are.
TEST(Types, ErrorMessagesCapWhatTheyEcho) {
  const std::string digits(100000, '7');
  const std::string echoed =
      phongcl::Error("f.json: bad '\xff\x1b[31m' and " + digits + " (\xc3\xa9)").what();
  EXPECT_EQ(echoed, "f.json: bad '\\xff\\x1b[31m' and " + std::string(20, '7') +
                        "...(100000 digits) (\xc3\xa9)");
  const std::string words = phongcl::Error("g.exr: " + std::string(5000, 'a')).what();
  EXPECT_EQ(words.size(), 1000u + std::string("...(4007 bytes more)").size()) << words;
  EXPECT_EQ(words.substr(1000), "...(4007 bytes more)");
  // A build failure keeps its log's lines.
  EXPECT_EQ(std::string(phongcl::Error("build failed:\nline 2", -11, "line 2").what()),
            "build failed:\nline 2");
}

TEST(Types, ChannelIndex) {
  const phongcl::Image image = rgb_image(1, 1, {1}, {2}, {3});
  EXPECT_EQ(image.channel_index("G"), 1u);
  EXPECT_THROW(image.channel_index("ambient.R"), phongcl::Error);
}

TEST(Types, ValidateMaterialIndicesNamesFirstPixel) {
  phongcl::GBuffer g(4, 3);
  g.set_pixel(0, {0, 0, 0}, {0, 0, 1}, -1);         // negative: background, not an error
  g.set_pixel(1 * 4 + 2, {0, 0, 0}, {0, 0, 1}, 7);  // (2, 1): the first bad one
  g.set_pixel(2 * 4 + 3, {0, 0, 0}, {0, 0, 1}, 9);
  g.name = "g.exr";
  try {
    phongcl::validate_material_indices(g, 3);
    FAIL() << "no error";
  } catch (const phongcl::Error& e) {
    EXPECT_STREQ(e.what(),
                 "g.exr: pixel (2, 1) has material index 7 but the scene has 3 materials");
  }
  EXPECT_NO_THROW(phongcl::validate_material_indices(g, 10));
  EXPECT_NO_THROW(phongcl::validate_material_indices(phongcl::GBuffer(4, 3), 1));  // empty: all 0
}

TEST(Types, ValidateSceneNamesTheValue) {
  phongcl::Scene scene;
  scene.materials.resize(1);
  EXPECT_NO_THROW(phongcl::validate_scene(scene));
  scene.observer[1] = kNaN;
  expect_error([&] { phongcl::validate_scene(scene, "s.json"); },
               "s.json: ", "observer must be finite");
  scene.observer[1] = 0;
  scene.lights.resize(4);
  scene.lights[3].intensity = {1, -0.5f, 1};
  expect_error([&] { phongcl::validate_scene(scene, "s.json"); },
               "s.json: ", "lights[3].intensity must be >= 0 (got [1, -0.5, 1])");
  scene.lights[3].intensity = {1, 1, 1};
  scene.lights[2].range = std::numeric_limits<float>::infinity();
  expect_error([&] { phongcl::validate_scene(scene, "s.json"); },
               "s.json: ", "lights[2].range must be finite");
  scene.lights[2].range = 0;
  scene.materials.clear();
  expect_error([&] { phongcl::validate_scene(scene, "s.json"); },
               "s.json: ", "at least one material");
}

// --- Scene JSON -------------------------------------------------------------------------------

const char* const kSpecExample = R"({
  "observer": [0, 0, 5],
  "background": [0, 0, 0],
  "materials": [ {"name": "glossy", "ambient": [0.05, 0.05, 0.05],
                  "diffuse": [0.6, 0.1, 0.1], "specular": [0.5, 0.5, 0.5],
                  "shininess": 32} ],
  "lights": [ {"position": [2, 3, 4], "intensity": [1, 1, 1]},
              {"position": [0, 1, 0], "intensity": [0.2, 0.2, 0.9], "range": 4} ]
})";

TEST_F(IoTest, LoadsTheSpecExample) {
  const phongcl::Scene s = phongcl::load_scene(write_text("scene.json", kSpecExample));
  EXPECT_EQ(s.observer, (phongcl::Vec3{0, 0, 5}));
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].name, "glossy");
  EXPECT_EQ(s.materials[0].ambient, (phongcl::Rgb{0.05f, 0.05f, 0.05f}));
  EXPECT_EQ(s.materials[0].diffuse, (phongcl::Rgb{0.6f, 0.1f, 0.1f}));
  EXPECT_EQ(s.materials[0].shininess, 32.0f);
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[0].range, 0.0f);
  EXPECT_EQ(s.lights[1].intensity, (phongcl::Rgb{0.2f, 0.2f, 0.9f}));
  EXPECT_EQ(s.lights[1].range, 4.0f);
}

TEST_F(IoTest, SceneOptionalKeys) {
  const phongcl::Scene s = phongcl::parse_scene(
      R"({"observer": [1, 2, 3], "lights": [],
          "materials": [{"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [0, 0, 0],
                         "shininess": 0}]})");
  EXPECT_EQ(s.background, (phongcl::Rgb{0, 0, 0}));
  EXPECT_EQ(s.materials[0].name, "");
  EXPECT_TRUE(s.lights.empty());
}

TEST_F(IoTest, SceneRoundTrip) {
  phongcl::Scene scene;
  scene.observer = {0.1f, -2.5f, 1e-7f};
  scene.background = {0.25f, 0.5f, 1.0f / 3.0f};
  phongcl::Material glossy{
      "glossy", {0.05f, 0.05f, 0.05f}, {0.6f, 0.1f, 0.1f}, {0.5f, 0.5f, 0.5f}, 32};
  phongcl::Material plain{"", {0, 0, 0}, {0.8f, 0.8f, 0.8f}, {0, 0, 0}, 0};
  scene.materials = {glossy, plain};
  scene.lights = {{{2, 3, 4}, {1, 1, 1}, 0}, {{0, 1, 0}, {0.2f, 0.2f, 0.9f}, 4.5f}};
  const std::string file = path("scene.json");
  phongcl::save_scene(scene, file);

  const phongcl::Scene s = phongcl::load_scene(file);
  EXPECT_EQ(s.observer, scene.observer);
  EXPECT_EQ(s.background, scene.background);
  ASSERT_EQ(s.materials.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(s.materials[i].name, scene.materials[i].name);
    EXPECT_EQ(s.materials[i].ambient, scene.materials[i].ambient);
    EXPECT_EQ(s.materials[i].diffuse, scene.materials[i].diffuse);
    EXPECT_EQ(s.materials[i].specular, scene.materials[i].specular);
    EXPECT_EQ(s.materials[i].shininess, scene.materials[i].shininess);
  }
  ASSERT_EQ(s.lights.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(s.lights[i].position, scene.lights[i].position);
    EXPECT_EQ(s.lights[i].intensity, scene.lights[i].intensity);
    EXPECT_EQ(s.lights[i].range, scene.lights[i].range);
  }

  // Readable output: short decimals, range only where set, no temporary file left.
  std::stringstream text;
  text << std::ifstream(file).rdbuf();
  EXPECT_NE(text.str().find("0.05,"), std::string::npos) << text.str();
  EXPECT_EQ(text.str().find("range"), text.str().rfind("range")) << text.str();
  EXPECT_EQ(entries(), (std::vector<std::string>{"scene.json"}));
}

TEST_F(IoTest, SaveSceneRejectsInvalidSceneAndWritesNothing) {
  phongcl::Scene scene;  // no materials
  expect_error([&] { phongcl::save_scene(scene, path("s.json")); }, "s.json",
               "at least one material");
  EXPECT_TRUE(entries().empty());
}

TEST_F(IoTest, MissingSceneFile) {
  expect_error([&] { phongcl::load_scene(path("nope.json")); }, "nope.json", "cannot open");
}

TEST_F(IoTest, SceneDirectoryIsNotAFile) {
  fs::create_directory(path("dir.json"));
  expect_error([&] { phongcl::load_scene(path("dir.json")); }, "dir.json", "is a directory");
}

struct BadScene {
  const char* name;
  const char* json;
  const char* expected;  // part of the message
};

// A valid scene with one replacement applied, so each case differs in one place only.
std::string scene_text(const std::string& materials, const std::string& lights,
                       const std::string& extra = "") {
  return R"({"observer": [0, 0, 5], )" + extra + R"("materials": [)" + materials +
         R"(], "lights": [)" + lights + "]}";
}

const char* const kMaterial =
    R"({"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [1, 1, 1], "shininess": 8})";
const char* const kLight = R"({"position": [1, 1, 1], "intensity": [1, 1, 1]})";

class SceneErrors : public IoTest, public ::testing::WithParamInterface<BadScene> {};

TEST_P(SceneErrors, NameTheFileAndTheProblemOnOneLine) {
  const std::string file = write_text("bad.json", GetParam().json);
  expect_error([&] { phongcl::load_scene(file); }, file + ": ", GetParam().expected);
}

const std::string kBadMaterialKey = scene_text(
    R"({"ambient": [0, 0, 0], "diffuse_color": [1, 1, 1], "specular": [1, 1, 1], "shininess": 8})",
    kLight);
const std::string kBadLightKey =
    scene_text(kMaterial, std::string(kLight) +
                              R"(, {"position": [1, 1, 1], "intensity": [1, 1, 1], "radius": 2})");
const std::string kUnknownTop = scene_text(kMaterial, kLight, R"("lightz": [], )");
const std::string kShortVector = scene_text(
    R"({"ambient": [0, 0, 0], "diffuse": [1, 1], "specular": [1, 1, 1], "shininess": 8})", kLight);
const std::string kLongVector =
    scene_text(kMaterial, R"({"position": [1, 1, 1, 1], "intensity": [1, 1, 1]})");
const std::string kNegativeIntensity = scene_text(
    kMaterial, std::string(kLight) + R"(, {"position": [1, 1, 1], "intensity": [1, -1, 1]})");
const std::string kNegativeShininess = scene_text(
    R"({"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [1, 1, 1], "shininess": -1})",
    kLight);
const std::string kNegativeKd = scene_text(
    R"({"ambient": [0, 0, 0], "diffuse": [1, -0.1, 1], "specular": [1, 1, 1], "shininess": 1})",
    kLight);
const std::string kStringShininess = scene_text(
    R"({"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [1, 1, 1], "shininess": "8"})",
    kLight);
const std::string kMissingShininess =
    scene_text(R"({"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [1, 1, 1]})", kLight);
const std::string kNumberName = scene_text(
    R"({"name": 3, "ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [1, 1, 1], "shininess": 8})",
    kLight);
const std::string kNegativeRange =
    scene_text(kMaterial, R"({"position": [1, 1, 1], "intensity": [1, 1, 1], "range": -2})");
const std::string kHugeNumber =
    scene_text(kMaterial, R"({"position": [1e999, 1, 1], "intensity": [1, 1, 1]})");
const std::string kFloatOverflow =
    scene_text(kMaterial, R"({"position": [1e39, 1, 1], "intensity": [1, 1, 1]})");
const std::string kNullNumber =
    scene_text(kMaterial, R"({"position": [null, 1, 1], "intensity": [1, 1, 1]})");
const std::string kNaNLiteral =
    scene_text(kMaterial, R"({"position": [NaN, 1, 1], "intensity": [1, 1, 1]})");
const std::string kNoMaterials = scene_text("", kLight);
const std::string kMaterialNotObject = scene_text("[1, 2]", kLight);
const std::string kBoolInVector =
    R"({"observer": [true, 0, 5], "materials": [)" + std::string(kMaterial) + R"(], "lights": []})";

INSTANTIATE_TEST_SUITE_P(
    Io, SceneErrors,
    ::testing::Values(
        BadScene{"NotJson", "{ observer: [0, 0, 5] ", "not valid JSON"},
        BadScene{"Empty", "", "not valid JSON"},
        BadScene{"TopLevelArray", "[1, 2, 3]", "the top level must be an object (got array)"},
        BadScene{"MissingObserver", R"({"materials": [], "lights": []})",
                 "missing required key 'observer'"},
        BadScene{"MissingLights", R"({"observer": [0, 0, 5], "materials": []})",
                 "missing required key 'lights'"},
        BadScene{"UnknownTopLevelKey", kUnknownTop.c_str(),
                 "unknown key 'lightz' in the top-level object"},
        BadScene{"UnknownMaterialKey", kBadMaterialKey.c_str(),
                 "unknown key 'diffuse_color' in materials[0]"},
        BadScene{"UnknownLightKey", kBadLightKey.c_str(), "unknown key 'radius' in lights[1]"},
        BadScene{"ShortVector", kShortVector.c_str(),
                 "materials[0].diffuse must be an array of 3 numbers (got an array of 2)"},
        BadScene{"LongVector", kLongVector.c_str(),
                 "lights[0].position must be an array of 3 numbers"},
        BadScene{"VectorIsString", R"({"observer": "here", "materials": [], "lights": []})",
                 "observer must be an array of 3 numbers (got string)"},
        BadScene{"BoolInVector", kBoolInVector.c_str(),
                 "observer[0] must be a number (got boolean)"},
        BadScene{"NegativeIntensity", kNegativeIntensity.c_str(),
                 "lights[1].intensity must be >= 0"},
        BadScene{"NegativeShininess", kNegativeShininess.c_str(),
                 "materials[0].shininess must be >= 0"},
        BadScene{"NegativeDiffuse", kNegativeKd.c_str(), "materials[0].diffuse must be >= 0"},
        BadScene{"NegativeRange", kNegativeRange.c_str(), "lights[0].range must be >= 0"},
        BadScene{"StringShininess", kStringShininess.c_str(),
                 "materials[0].shininess must be a number (got string)"},
        BadScene{"MissingShininess", kMissingShininess.c_str(),
                 "missing required key 'shininess' in materials[0]"},
        BadScene{"NumberName", kNumberName.c_str(), "materials[0].name must be a string"},
        BadScene{"InfiniteNumber", kHugeNumber.c_str(),
                 "not valid JSON: number overflow parsing '1e999'"},
        BadScene{"FloatOverflow", kFloatOverflow.c_str(), "lights[0].position must be finite"},
        BadScene{"NullNumber", kNullNumber.c_str(),
                 "lights[0].position[0] must be a number (got null"},
        BadScene{"NaNLiteral", kNaNLiteral.c_str(), "not valid JSON"},
        BadScene{"NoMaterials", kNoMaterials.c_str(), "at least one material"},
        BadScene{"MaterialNotObject", kMaterialNotObject.c_str(),
                 "materials[0] must be an object (got array)"}),
    [](const ::testing::TestParamInfo<BadScene>& param_info) {
      return std::string(param_info.param.name);
    });

// `count` copies of kLight, the first replaced by `first`.
std::string lights_text(std::size_t count, const std::string& first = kLight) {
  std::string text = first;
  for (std::size_t i = 1; i < count; ++i) text += std::string(", ") + kLight;
  return text;
}

TEST_F(IoTest, SceneKeyGivenTwiceDeepInTheFileIsRefused) {
  // In the last of 1,000 lights, and in the second material.
  const std::string in_light = scene_text(
      kMaterial,
      lights_text(999) +
          R"(, {"position": [1, 1, 1], "range": 2, "intensity": [1, 1, 1], "range": 3})");
  EXPECT_EQ(expect_error([&] { phongcl::parse_scene(in_light, "s.json"); }, "s.json", ""),
            "s.json: key 'range' is given twice in one object");
  const std::string in_material = scene_text(
      std::string(kMaterial) +
          R"(, {"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [1, 1, 1], "diffuse": [1, 1, 1], "shininess": 8})",
      kLight);
  EXPECT_EQ(expect_error([&] { phongcl::parse_scene(in_material, "s.json"); }, "s.json", ""),
            "s.json: key 'diffuse' is given twice in one object");
  // The same keys once each are fine.
  EXPECT_EQ(phongcl::parse_scene(scene_text(kMaterial, lights_text(1000))).lights.size(), 1000u);
}

// max_lights and max_materials are checked against the count of the whole list before any of
// its elements is read: the unknown key in the first light does not stop a scene of too many
// lights first, and the message has the count of all of them.
TEST_F(IoTest, SceneLimitsAreCheckedByCountBeforeTheListIsRead) {
  const std::string bad_first = R"({"position": [1, 1, 1], "intensity": [1, 1, 1], "colour": 1})";
  const std::string text = scene_text(kMaterial, lights_text(5000, bad_first));
  phongcl::Limits limits;
  limits.max_lights = 4000;
  EXPECT_EQ(expect_error([&] { phongcl::parse_scene(text, "s.json", limits); }, "s.json", ""),
            "s.json: lights: 5000 is more than the limit of 4000 (max lights)");
  limits.max_lights = 5000;  // within the limit, the lights are read
  expect_error([&] { phongcl::parse_scene(text, "s.json", limits); }, "s.json",
               "unknown key 'colour' in lights[0]");

  const std::string materials =
      R"({"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [1, 1, 1], "shininess": -1}, )" +
      std::string(kMaterial) + ", " + kMaterial;
  limits.max_materials = 2;
  EXPECT_EQ(
      expect_error([&] { phongcl::parse_scene(scene_text(materials, kLight), "s.json", limits); },
                   "s.json", ""),
      "s.json: materials: 3 is more than the limit of 2 (max materials)");
}

// A text that is not JSON is refused as such, as it always was, even where the reader meets a
// wrong value before the fault; and so is anything after the top-level object.
TEST_F(IoTest, SceneThatIsNotJsonIsRefusedAsSuchWhateverElseIsWrong) {
  expect_error(
      [&] {
        phongcl::parse_scene(R"({"observer": "here", "materials": [], "lights": [})", "s.json");
      },
      "s.json", "s.json: not valid JSON: ");
  expect_error([&] { phongcl::parse_scene(R"([1, 2] 3)", "s.json"); }, "s.json",
               "s.json: not valid JSON: ");
  expect_error([&] { phongcl::parse_scene(scene_text(kMaterial, kLight) + " x", "s.json"); },
               "s.json", "s.json: not valid JSON: ");
  expect_error([&] { phongcl::parse_scene(scene_text(kMaterial, kLight) + "}", "s.json"); },
               "s.json", "s.json: not valid JSON: ");
  EXPECT_EQ(phongcl::parse_scene(scene_text(kMaterial, kLight) + " \n\t").lights.size(), 1u);
  // Keys and strings are compared unescaped, as JSON means them.
  EXPECT_EQ(phongcl::parse_scene(
                scene_text(kMaterial, R"({"\u0070osition": [1, 2, 3], "intensity": [1, 1, 1]})"))
                .lights[0]
                .position,
            (phongcl::Vec3{1, 2, 3}));
}

// A scene of the default limit of 262,144 lights (the floor of phongcl_many_lights) with
// every light type and optional key, and materials with names and passes that need escaping,
// saved and loaded back exactly, float for float.
TEST_F(IoTest, BigSceneRoundTripsExactly) {
  phongcl::LightFieldOptions field;
  field.width = field.height = 1;
  field.light_count = int(phongcl::Limits{}.max_lights) - 3;
  phongcl::Scene scene = phongcl::make_light_field(field).scene;
  scene.background = {1e-45f, std::numeric_limits<float>::max(), 1.17549435e-38f};
  phongcl::Light spot{{-1e30f, 2.5e-7f, 3}, {2.5f, 0.6f, 0.3f}};
  spot.type = phongcl::LightType::spot;
  spot.direction = {0, -1, -0.3f};
  spot.inner_cone_angle = 0.25f;
  spot.outer_cone_angle = 1.57079637f;
  spot.attenuation = {0.5f, 0, 0.03f};
  phongcl::Light sun{{0, 0, 0}, {1, 0.92f, 0.8f}};
  sun.type = phongcl::LightType::directional;
  sun.direction = {-0.6f, -0.5f, -0.4f};
  phongcl::Light bulb{{-1, 0.7f, 1}, {1.2f, 1.05f, 0.85f}, 0.125f};
  bulb.attenuation = {0, 0, 1};
  scene.lights.insert(scene.lights.begin() + 1000, spot);
  scene.lights.push_back(sun);
  scene.lights.push_back(bulb);
  scene.materials.push_back(
      {"quote \" backslash \\ tab \t \u00e9 \u2603", {0, 0, 0}, {1, 1, 1}, {0, 0, 0}, 0});
  scene.materials.back().diffuse_pass = "View Layer.DiffCol";
  scene.materials.back().specular_pass = "GlossCol";
  scene.materials.back().ambient_pass = "AO";
  const std::string file = path("big.json");
  phongcl::save_scene(scene, file);

  const phongcl::Scene s = phongcl::load_scene(file);
  EXPECT_EQ(s.observer, scene.observer);
  EXPECT_EQ(s.background, scene.background);
  ASSERT_EQ(s.materials.size(), scene.materials.size());
  for (std::size_t i = 0; i < s.materials.size(); ++i) {
    const phongcl::Material &a = s.materials[i], &b = scene.materials[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.ambient, b.ambient);
    EXPECT_EQ(a.diffuse, b.diffuse);
    EXPECT_EQ(a.specular, b.specular);
    EXPECT_EQ(a.shininess, b.shininess);
    EXPECT_EQ(a.ambient_pass, b.ambient_pass);
    EXPECT_EQ(a.diffuse_pass, b.diffuse_pass);
    EXPECT_EQ(a.specular_pass, b.specular_pass);
  }
  ASSERT_EQ(s.lights.size(), scene.lights.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < s.lights.size(); ++i) {
    const phongcl::Light &a = s.lights[i], &b = scene.lights[i];
    const bool same =
        a.type == b.type && a.intensity == b.intensity &&
        (a.type == phongcl::LightType::directional ||
         (a.position == b.position && a.range == b.range && a.attenuation == b.attenuation)) &&
        (a.type == phongcl::LightType::point || a.direction == b.direction) &&
        (a.type != phongcl::LightType::spot ||
         (a.inner_cone_angle == b.inner_cone_angle && a.outer_cone_angle == b.outer_cone_angle));
    if (!same && differ++ < 5) ADD_FAILURE() << "light " << i << " differs after the round trip";
  }
  EXPECT_EQ(differ, 0u);
  // One light a line: the file grows with the lights, not with the indentation.
  std::ifstream in(file);
  const auto lines = std::count(std::istreambuf_iterator<char>(in), {}, '\n');
  EXPECT_EQ(std::size_t(lines), scene.lights.size() + scene.materials.size() + 8);
}

// --- G-buffer EXR -----------------------------------------------------------------------------

phongcl::GBuffer sample_gbuffer(int width, int height, bool with_material) {
  phongcl::GBuffer g(width, height);
  for (std::size_t i = 0; i < g.pixel_count(); ++i) {
    if (i % 5 == 3) continue;  // background (NaN position)
    const float f = float(i);
    g.set_pixel(i, {f * 0.5f, -f, 1e6f + f}, {0.1f * f, 1, -f},
                with_material ? int32_t(i % 4) - 1 : 0);
  }
  return g;
}

TEST_F(IoTest, GBufferRoundTrip) {
  for (bool with_material : {false, true}) {
    const phongcl::GBuffer g = sample_gbuffer(7, 3, with_material);
    ASSERT_EQ(g.material.empty(), !with_material);
    phongcl::save_gbuffer(g, path("g.exr"));
    expect_same_gbuffer(phongcl::load_gbuffer(path("g.exr")), g);
    EXPECT_EQ(entries(), (std::vector<std::string>{"g.exr"}));
  }
  // The file has the channel names of docs/formats.md, as float.
  auto in = OIIO::ImageInput::open(path("g.exr"));
  ASSERT_TRUE(in);
  std::vector<std::string> names = in->spec().channelnames;
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names,
            (std::vector<std::string>{"N.X", "N.Y", "N.Z", "P.X", "P.Y", "P.Z", "material"}));
  EXPECT_EQ(in->spec().format, OIIO::TypeDesc::FLOAT);
}

TEST_F(IoTest, GBufferRowsAreThoseOfTheWholeFile) {
  // 300 rows: bands across and within zip's 16-line blocks and strips, with a colour pass.
  phongcl::GBuffer g = sample_gbuffer(37, 300, true);
  phongcl::GBuffer::ColourPass& diffuse = g.colour_passes["DiffCol"];
  for (std::vector<float>* plane : {&diffuse.r, &diffuse.g, &diffuse.b}) {
    plane->resize(g.pixel_count());
    for (std::size_t i = 0; i < plane->size(); ++i) (*plane)[i] = float(i % 97) / 97.0f;
  }
  phongcl::save_gbuffer(g, path("g.exr"));
  EXPECT_EQ(phongcl::gbuffer_size(path("g.exr")), std::make_pair(37, 300));
  const phongcl::GBuffer whole = phongcl::load_gbuffer(path("g.exr"), {}, {"DiffCol"});
  for (const auto& [first, rows] : std::vector<std::pair<int, int>>{
           {0, 300}, {0, 16}, {16, 100}, {7, 1}, {250, 50}, {299, 1}, {120, 0}}) {
    const phongcl::GBuffer band =
        phongcl::load_gbuffer_rows(path("g.exr"), first, rows, {}, {"DiffCol"});
    const phongcl::GBuffer expected = whole.rows(first, rows);
    SCOPED_TRACE("rows " + std::to_string(first) + " + " + std::to_string(rows));
    expect_same_gbuffer(band, expected);
    EXPECT_EQ(band.first_row, first);
    EXPECT_EQ(band.colour_passes.at("DiffCol").b, expected.colour_passes.at("DiffCol").b);
  }
  EXPECT_EQ(phongcl::load_gbuffer_rows(path("g.exr"), 280, -1).height, 20);
  for (const auto& [first, rows] : std::vector<std::pair<int, int>>{{290, 20}, {-1, 5}}) {
    try {
      phongcl::load_gbuffer_rows(path("g.exr"), first, rows);
      FAIL() << "no error for rows " << first << " + " << rows;
    } catch (const phongcl::Error& e) {
      EXPECT_NE(
          std::string(e.what()).find(path("g.exr") + ": rows " + std::to_string(first) + " to " +
                                     std::to_string(first + rows) + " are not within its 300 rows"),
          std::string::npos)
          << e.what();
    }
  }
}

TEST_F(IoTest, ABandsBadMaterialIndexIsNamedByItsRowInTheFrame) {
  phongcl::GBuffer g = sample_gbuffer(8, 200, false);
  g.material.assign(g.pixel_count(), 0);
  g.material[std::size_t(130) * 8 + 3] = 5;
  phongcl::save_gbuffer(g, path("g.exr"));
  const phongcl::GBuffer loaded = phongcl::load_gbuffer_rows(path("g.exr"), 112, 40);
  const phongcl::GBuffer cut = phongcl::load_gbuffer(path("g.exr")).rows(96, 64).rows(16, 40);
  for (const phongcl::GBuffer* band : {&loaded, &cut}) {
    EXPECT_EQ(band->first_row, 112);
    try {
      phongcl::validate_material_indices(*band, 2);
      FAIL() << "no error";
    } catch (const phongcl::Error& e) {
      EXPECT_NE(std::string(e.what()).find(": pixel (3, 130) has material index 5"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST_F(IoTest, GBufferLowercaseRgbNamesAndMaterialRounding) {
  // 4 x 1 pixels; channels in an unusual order, lowercase r/g/b suffixes.
  const std::vector<std::string> channels = {"n.r", "n.g", "n.b", "Material", "p.r", "p.g", "p.b"};
  const std::vector<float> material = {0.9999f, 2.2f, kNaN, -3.0f};
  std::vector<float> pixels;
  for (int i = 0; i < 4; ++i) {
    const float f = float(i);
    const std::vector<float> px = {0, 0, 1, material[std::size_t(i)], f, f + 10, f + 20};
    pixels.insert(pixels.end(), px.begin(), px.end());
  }
  write_exr(path("g.exr"), 4, 1, channels, pixels);

  const phongcl::GBuffer g = phongcl::load_gbuffer(path("g.exr"));
  ASSERT_EQ(g.width, 4);
  ASSERT_EQ(g.height, 1);
  EXPECT_EQ(g.position_x, (std::vector<float>{0, 1, 2, 3}));
  EXPECT_EQ(g.position_y, (std::vector<float>{10, 11, 12, 13}));
  EXPECT_EQ(g.position_z, (std::vector<float>{20, 21, 22, 23}));
  EXPECT_EQ(g.normal_z, (std::vector<float>{1, 1, 1, 1}));
  EXPECT_EQ(g.material, (std::vector<int32_t>{1, 2, -1, -1}));  // NaN and negative: background
}

// A G-buffer of width x 1 pixels (P = (i, 0, 0), N = (0, 0, 1)) whose material channel
// is stored as OpenEXR's 32-bit UINT.
void write_uint_material_exr(const std::string& file, const std::vector<uint32_t>& material) {
  const int width = int(material.size());
  OIIO::ImageSpec spec(width, 1, 7, OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "material"};
  spec.channelformats = std::vector<OIIO::TypeDesc>(6, OIIO::TypeDesc::FLOAT);
  spec.channelformats.push_back(OIIO::TypeDesc::UINT32);
  spec.alpha_channel = -1;
  std::vector<unsigned char> pixels;  // native: 6 floats and a uint32 per pixel
  for (int i = 0; i < width; ++i) {
    const float values[6] = {float(i), 0, 0, 0, 0, 1};
    const auto* bytes = reinterpret_cast<const unsigned char*>(values);
    pixels.insert(pixels.end(), bytes, bytes + sizeof values);
    const auto* index = reinterpret_cast<const unsigned char*>(&material[std::size_t(i)]);
    pixels.insert(pixels.end(), index, index + sizeof(uint32_t));
  }
  auto out = OIIO::ImageOutput::create(file);
  ASSERT_TRUE(out && out->open(file, spec)) << OIIO::geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UNKNOWN, pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

TEST_F(IoTest, UintMaterialChannelsAreReadByValue) {
  write_uint_material_exr(path("g.exr"), {1, 2, 5, 0});
  EXPECT_EQ(phongcl::load_gbuffer(path("g.exr")).material, (std::vector<int32_t>{1, 2, 5, 0}));
  // Past any scene's materials: refused with the value as stored.
  write_uint_material_exr(path("g.exr"), {1, 4294967295u});
  expect_error([&] { phongcl::load_gbuffer(path("g.exr")); }, "g.exr",
               "pixel (1, 0) has material index 4294967295, past the 65536 materials a scene "
               "may have (max materials)");
  phongcl::Limits limits;
  limits.max_materials = 5;
  write_uint_material_exr(path("g.exr"), {1, 2, 5, 0});
  expect_error([&] { phongcl::load_gbuffer(path("g.exr"), limits); }, "g.exr",
               "pixel (2, 0) has material index 5, past the 5 materials");
}

TEST_F(IoTest, AMaterialIndexOfInfinityIsRefusedWithItsValue) {
  const float inf = std::numeric_limits<float>::infinity();
  for (const auto& [value, text] :
       std::vector<std::pair<float, std::string>>{{inf, "material index inf,"},
                                                  {1e30f, "material index 1e+30,"},
                                                  {65536.4f, "material index 65536,"}}) {
    write_exr(path("g.exr"), 2, 1, {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "material"},
              {0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 1, value});
    expect_error([&] { phongcl::load_gbuffer(path("g.exr")); }, "g.exr",
                 "pixel (1, 0) has " + text);
  }
  // Below the limit but -Inf and NaN: background, as negative indices.
  write_exr(path("g.exr"), 2, 1, {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "material"},
            {0, 0, 0, 0, 0, 1, -inf, 0, 0, 0, 0, 0, 1, kNaN});
  EXPECT_EQ(phongcl::load_gbuffer(path("g.exr")).material, (std::vector<int32_t>{-1, -1}));
}

// Renderers write tiled EXR files too: the same G-buffer, whole or by rows, and load_image.
TEST_F(IoTest, TiledGBuffersAreRead) {
  const phongcl::GBuffer g = sample_gbuffer(37, 45, true);
  phongcl::save_gbuffer(g, path("lines.exr"));
  const phongcl::Image lines = phongcl::load_image(path("lines.exr"));
  OIIO::ImageSpec spec(g.width, g.height, int(lines.channels.size()), OIIO::TypeDesc::FLOAT);
  spec.channelnames = lines.channels;
  spec.alpha_channel = -1;
  spec.tile_width = 16;
  spec.tile_height = 8;
  std::vector<float> pixels(lines.planes.size());
  const std::size_t n = lines.pixel_count(), count = lines.channels.size();
  for (std::size_t c = 0; c < count; ++c) {
    for (std::size_t i = 0; i < n; ++i) pixels[i * count + c] = lines.plane(c)[i];
  }
  auto out = OIIO::ImageOutput::create(path("tiles.exr"));
  ASSERT_TRUE(out && out->open(path("tiles.exr"), spec)) << OIIO::geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close());
  {
    auto in = OIIO::ImageInput::open(path("tiles.exr"));
    ASSERT_TRUE(in);
    ASSERT_EQ(in->spec().tile_height, 8);  // really tiled
  }
  expect_same_gbuffer(phongcl::load_gbuffer(path("tiles.exr")), g);
  for (const auto& [first, rows] :
       std::vector<std::pair<int, int>>{{0, 45}, {3, 1}, {7, 10}, {8, 8}, {40, 5}}) {
    expect_same_gbuffer(phongcl::load_gbuffer_rows(path("tiles.exr"), first, rows),
                        g.rows(first, rows));
  }
  const phongcl::Image tiles = phongcl::load_image(path("tiles.exr"));
  EXPECT_EQ(tiles.channels, lines.channels);
  expect_same_planes(tiles.planes, lines.planes);
}

TEST_F(IoTest, GBufferBlenderMultilayer) {
  // The passes Blender writes into a multilayer EXR, in its (alphabetical) order, for two
  // view layers; the first layer is used.
  std::vector<std::string> channels;
  for (const char* layer : {"ViewLayer", "ZLayer"}) {
    for (const char* pass :
         {"Combined.A", "Combined.B", "Combined.G", "Combined.R", "Depth.Z", "Normal.X", "Normal.Y",
          "Normal.Z", "Position.X", "Position.Y", "Position.Z"}) {
      channels.push_back(std::string(layer) + "." + pass);
    }
  }
  const int width = 3, height = 2;
  std::vector<float> pixels;
  for (int i = 0; i < width * height; ++i) {
    const float f = float(i);
    for (float layer_offset : {0.0f, 100.0f}) {
      const std::vector<float> px = {1,
                                     0.5f,
                                     0.5f,
                                     0.5f,
                                     7,
                                     layer_offset,
                                     1,
                                     0,  // normal
                                     layer_offset + f,
                                     layer_offset + 2 * f,
                                     layer_offset - f};
      pixels.insert(pixels.end(), px.begin(), px.end());
    }
  }
  write_exr(path("blender.exr"), width, height, channels, pixels);

  const phongcl::GBuffer g = phongcl::load_gbuffer(path("blender.exr"));
  ASSERT_EQ(g.pixel_count(), 6u);
  EXPECT_EQ(g.position_x, (std::vector<float>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(g.position_y, (std::vector<float>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(g.position_z, (std::vector<float>{0, -1, -2, -3, -4, -5}));
  EXPECT_EQ(g.normal_x, (std::vector<float>(6, 0)));
  EXPECT_EQ(g.normal_y, (std::vector<float>(6, 1)));
  EXPECT_TRUE(g.material.empty());
}

TEST_F(IoTest, GBufferBlenderMaterialIndexAndColourPasses) {
  // Blender's Material Index, Diffuse Color and Glossy Color passes (pixel-interleaved,
  // channels in Blender's alphabetical order); IndexMA is the material index when there is
  // no "material" channel, and only the colour passes asked for are read.
  const std::vector<std::string> channels = {
      "ViewLayer.DiffCol.B",  "ViewLayer.DiffCol.G",  "ViewLayer.DiffCol.R",
      "ViewLayer.GlossCol.B", "ViewLayer.GlossCol.G", "ViewLayer.GlossCol.R",
      "ViewLayer.IndexMA.X",  "ViewLayer.Normal.X",   "ViewLayer.Normal.Y",
      "ViewLayer.Normal.Z",   "ViewLayer.Position.X", "ViewLayer.Position.Y",
      "ViewLayer.Position.Z"};
  std::vector<float> pixels;
  for (int i = 0; i < 4; ++i) {
    const float f = float(i);
    const std::vector<float> px = {0.3f + f, 0.2f + f, 0.1f + f, 0.6f, 0.5f, 0.4f, float(i % 3),
                                   0,        0,        1,        f,    0,    0};
    pixels.insert(pixels.end(), px.begin(), px.end());
  }
  write_exr(path("blender.exr"), 2, 2, channels, pixels);

  const phongcl::GBuffer g = phongcl::load_gbuffer(path("blender.exr"), {}, {"DiffCol"});
  EXPECT_EQ(g.material, (std::vector<int32_t>{0, 1, 2, 0}));
  ASSERT_EQ(g.colour_passes.size(), 1u);  // GlossCol was not asked for
  const phongcl::GBuffer::ColourPass& diffuse = g.colour_passes.at("DiffCol");
  EXPECT_EQ(diffuse.r, (std::vector<float>{0.1f, 1.1f, 2.1f, 3.1f}));
  EXPECT_EQ(diffuse.g, (std::vector<float>{0.2f, 1.2f, 2.2f, 3.2f}));
  EXPECT_EQ(diffuse.b, (std::vector<float>{0.3f, 1.3f, 2.3f, 3.3f}));
  const phongcl::GBuffer both =
      phongcl::load_gbuffer(path("blender.exr"), {}, {"DiffCol", "GlossCol"});
  EXPECT_EQ(both.colour_passes.at("GlossCol").r, (std::vector<float>(4, 0.4f)));

  expect_error([&] { phongcl::load_gbuffer(path("blender.exr"), {}, {"Emit"}); }, "blender.exr: ",
               "no colour pass 'Emit' (channels Emit.R/G/B or <layer>.Emit.R/G/B)");

  // save_gbuffer writes the passes, and they read back.
  phongcl::save_gbuffer(both, path("again.exr"));
  const phongcl::GBuffer again =
      phongcl::load_gbuffer(path("again.exr"), {}, {"DiffCol", "GlossCol"});
  EXPECT_EQ(again.colour_passes.at("DiffCol").g, diffuse.g);
  EXPECT_EQ(again.material, g.material);
}

TEST_F(IoTest, GBufferMultiPart) {
  // Part 0 holds only colour; the geometry is in part 1.
  const std::string file = path("parts.exr");
  OIIO::ImageSpec specs[2] = {OIIO::ImageSpec(2, 1, 3, OIIO::TypeDesc::FLOAT),
                              OIIO::ImageSpec(2, 1, 6, OIIO::TypeDesc::FLOAT)};
  specs[0].attribute("name", "beauty");
  specs[1].attribute("name", "geometry");
  specs[1].channelnames = {"Layer.Normal.X",   "Layer.Normal.Y",   "Layer.Normal.Z",
                           "Layer.Position.X", "Layer.Position.Y", "Layer.Position.Z"};
  auto out = OIIO::ImageOutput::create(file);
  ASSERT_TRUE(out && out->supports("multiimage"));
  ASSERT_TRUE(out->open(file, 2, specs)) << out->geterror();
  const std::vector<float> beauty(6, 0.5f);
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, beauty.data())) << out->geterror();
  ASSERT_TRUE(out->open(file, specs[1], OIIO::ImageOutput::AppendSubimage)) << out->geterror();
  const std::vector<float> geometry = {0, 0, 1, 1, 2, 3, /**/ 0, 1, 0, 4, 5, 6};
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, geometry.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();

  const phongcl::GBuffer g = phongcl::load_gbuffer(file);
  EXPECT_EQ(g.position_x, (std::vector<float>{1, 4}));
  EXPECT_EQ(g.position_z, (std::vector<float>{3, 6}));
  EXPECT_EQ(g.normal_y, (std::vector<float>{0, 1}));
}

TEST_F(IoTest, GBufferMissingNormals) {
  write_exr(path("g.exr"), 1, 1, {"P.X", "P.Y", "P.Z"}, {1, 2, 3});
  expect_error([&] { phongcl::load_gbuffer(path("g.exr")); }, "g.exr: ", "no normal channels");
}

TEST_F(IoTest, GBufferMissingPositions) {
  write_exr(path("g.exr"), 1, 1, {"R", "G", "B", "N.X", "N.Y", "N.Z"}, {1, 2, 3, 0, 0, 1});
  expect_error([&] { phongcl::load_gbuffer(path("g.exr")); },
               "g.exr: ", "no position channels (expected P.X/P.Y/P.Z or <layer>.Position.X");
}

TEST_F(IoTest, GBufferPartialTriple) {
  write_exr(path("g.exr"), 1, 1, {"P.X", "P.Y", "N.X", "N.Y", "N.Z"}, {1, 2, 0, 0, 1});
  expect_error([&] { phongcl::load_gbuffer(path("g.exr")); },
               "g.exr: ", "incomplete position channels 'P.*' (no Z channel)");
}

TEST_F(IoTest, GBufferTruncated) {
  // Incompressible content, so that half of the file holds half of the pixel data.
  phongcl::GBuffer g(64, 64);
  uint32_t state = 12345;
  for (std::size_t i = 0; i < g.pixel_count(); ++i) {
    auto next = [&] { return float((state = state * 1664525u + 1013904223u) >> 8) / 16777216.0f; };
    g.set_pixel(i, {next(), next(), next()}, {next(), next(), next()});
  }
  phongcl::save_gbuffer(g, path("g.exr"));
  fs::resize_file(path("g.exr"), fs::file_size(path("g.exr")) / 2);
  expect_error([&] { phongcl::load_gbuffer(path("g.exr")); }, "g.exr: ", "");
}

TEST_F(IoTest, GBufferNotAnImage) {
  write_text("g.exr", "this is not an image\n");
  expect_error([&] { phongcl::load_gbuffer(path("g.exr")); }, "g.exr: ", "cannot read image");
}

TEST_F(IoTest, GBufferMissingFile) {
  expect_error([&] { phongcl::load_gbuffer(path("none.exr")); }, "none.exr: ", "does not exist");
}

// --- Output images ----------------------------------------------------------------------------

TEST_F(IoTest, ExrImageRoundTripIsFloat32) {
  phongcl::Image image;
  image.width = 3;
  image.height = 2;
  image.channels = {"R", "G", "B", "ambient.R", "ambient.G", "ambient.B"};
  for (std::size_t i = 0; i < image.pixel_count() * image.channels.size(); ++i) {
    // Values that half floats would change.
    image.planes.push_back(float(i) * 1.0001f - 3.3f + (i == 5 ? 1e30f : 0.0f) +
                           (i == 6 ? 1e-30f : 0.0f));
  }
  phongcl::save_image(image, path("out.exr"));
  EXPECT_EQ(entries(), (std::vector<std::string>{"out.exr"}));

  const phongcl::Image loaded = phongcl::load_image(path("out.exr"));
  EXPECT_EQ(loaded.width, 3);
  EXPECT_EQ(loaded.height, 2);
  ASSERT_EQ(loaded.channels.size(), image.channels.size());
  for (const std::string& channel : image.channels) {
    const std::size_t a = image.channel_index(channel), b = loaded.channel_index(channel);
    for (std::size_t i = 0; i < image.pixel_count(); ++i) {
      EXPECT_EQ(loaded.plane(b)[i], image.plane(a)[i]);
    }
  }
  auto in = OIIO::ImageInput::open(path("out.exr"));
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().format, OIIO::TypeDesc::FLOAT);
  EXPECT_TRUE(in->spec().channelformats.empty());
}

TEST_F(IoTest, ExrOutputIsReproducible) {
  // No time stamp or other varying metadata: the same image gives the same bytes.
  const phongcl::Image image = rgb_image(2, 1, {0.1f, 0.2f}, {0.3f, 0.4f}, {0.5f, 0.6f});
  auto bytes = [&](const std::string& name) {
    phongcl::save_image(image, path(name));
    std::stringstream text;
    text << std::ifstream(path(name), std::ios::binary).rdbuf();
    return text.str();
  };
  const std::string first = bytes("a.exr");
  ::sleep(1);  // a time stamp would now differ
  EXPECT_EQ(bytes("b.exr"), first);
}

TEST_F(IoTest, PngIsSrgbEncoded) {
  // Linear values and their 8-bit sRGB codes (IEC 61966-2-1): 0.5 -> 188 (gamma 2.2 would
  // give 186); 0.0031308 is where the linear segment (12.92 x) meets the power curve.
  const std::vector<float> linear = {0.5f, 0.0031308f, 0.0031309f, 0.002f, 0.0f,
                                     1.0f, 2.0f,       -1.0f,      kNaN};
  const std::vector<uint8_t> codes = {188, 10, 10, 7, 0, 255, 255, 0, 0};
  const int n = int(linear.size());
  std::vector<float> half(linear);
  for (float& v : half) v *= 0.5f;
  phongcl::save_image(rgb_image(n, 1, linear, half, std::vector<float>(linear.size(), 0.25f)),
                      path("out.png"));

  int channels = 0;
  const std::vector<uint8_t> pixels = read_uint8(path("out.png"), &channels);
  ASSERT_EQ(channels, 3);
  ASSERT_EQ(pixels.size(), std::size_t(n) * 3);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(int(pixels[std::size_t(i) * 3]), int(codes[std::size_t(i)]))
        << linear[std::size_t(i)];
  }
  EXPECT_EQ(int(pixels[2]), 137);  // 0.25

  // Exposure +1 doubles: the green plane (linear / 2) now encodes like the red one did.
  phongcl::SaveOptions options;
  options.exposure = 1;
  phongcl::save_image(rgb_image(n, 1, linear, half, std::vector<float>(linear.size(), 0.25f)),
                      path("out.png"), options);
  const std::vector<uint8_t> brighter = read_uint8(path("out.png"), &channels);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(int(brighter[std::size_t(i) * 3 + 1]), int(codes[std::size_t(i)])) << i;
  }
  EXPECT_EQ(int(brighter[2]), 188);  // 0.25 * 2
  EXPECT_EQ(entries(), (std::vector<std::string>{"out.png"}));
}

TEST_F(IoTest, JpegIsWritten) {
  phongcl::save_image(rgb_image(2, 2, {0.5f, 0.5f, 0.5f, 0.5f}, {0, 0, 0, 0}, {1, 1, 1, 1}),
                      path("out.jpg"));
  int channels = 0;
  const std::vector<uint8_t> pixels = read_uint8(path("out.jpg"), &channels);
  ASSERT_EQ(channels, 3);
  EXPECT_NEAR(int(pixels[0]), 188, 3);
}

TEST_F(IoTest, UnsupportedExtension) {
  const phongcl::Image image = rgb_image(1, 1, {1}, {1}, {1});
  const std::string message =
      expect_error([&] { phongcl::save_image(image, path("out.tiff")); }, "out.tiff", "");
  EXPECT_EQ(message, path("out.tiff") + ": unsupported output format (use .exr, .png or .jpg)");
  EXPECT_TRUE(entries().empty());
}

TEST_F(IoTest, MissingOutputDirectory) {
  const phongcl::Image image = rgb_image(1, 1, {1}, {1}, {1});
  for (const char* name : {"x.png", "x.exr"}) {
    const std::string file = path(std::string("out/") + name);
    const std::string message = expect_error([&] { phongcl::save_image(image, file); }, file, "");
    EXPECT_EQ(message, file + ": output directory '" + path("out") + "' does not exist");
  }
  expect_error([&] { phongcl::save_gbuffer(phongcl::GBuffer(1, 1), path("out/g.exr")); },
               "out/g.exr", "does not exist");
  expect_error([&] { phongcl::save_scene(phongcl::parse_scene(kSpecExample), path("out/s.json")); },
               "out/s.json", "does not exist");
  EXPECT_TRUE(entries().empty());
  write_text("file", "");
  expect_error([&] { phongcl::save_image(image, path("file/x.png")); }, "file/x.png",
               "output directory '" + path("file") + "' is not a directory");
}

TEST_F(IoTest, FailedWriteLeavesNothing) {
  // The final name is a directory: writing succeeds, the rename fails, the temporary goes.
  fs::create_directory(path("out.exr"));
  const phongcl::Image image = rgb_image(1, 1, {1}, {1}, {1});
  expect_error([&] { phongcl::save_image(image, path("out.exr")); }, "out.exr", "");
  EXPECT_EQ(entries(), (std::vector<std::string>{"out.exr"}));
  EXPECT_TRUE(fs::is_directory(path("out.exr")));
}

TEST_F(IoTest, OverwritesExistingOutput) {
  write_text("out.png", "old");
  phongcl::save_image(rgb_image(1, 1, {1}, {1}, {1}), path("out.png"));
  int channels = 0;
  EXPECT_EQ(read_uint8(path("out.png"), &channels), (std::vector<uint8_t>{255, 255, 255}));
}

TEST_F(IoTest, MalformedImagesAreRejected) {
  phongcl::Image image = rgb_image(2, 1, {1, 1}, {1, 1}, {1, 1});
  image.planes.pop_back();
  expect_error([&] { phongcl::save_image(image, path("out.exr")); }, "out.exr", "malformed");
  phongcl::Image no_rgb;
  no_rgb.width = no_rgb.height = 1;
  no_rgb.channels = {"Y"};
  no_rgb.planes = {0.5f};
  expect_error([&] { phongcl::save_image(no_rgb, path("out.png")); }, "out.png", "no channel 'R'");
  EXPECT_TRUE(entries().empty());
}

TEST_F(IoTest, LoadImageErrors) {
  expect_error([&] { phongcl::load_image(path("none.exr")); }, "none.exr", "does not exist");
  write_text("text.exr", "not an image");
  expect_error([&] { phongcl::load_image(path("text.exr")); }, "text.exr", "cannot read image");
}

}  // namespace
