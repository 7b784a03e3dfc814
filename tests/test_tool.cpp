// The phongcl tool: good runs produce their outputs, bad input ends in exit code 1
// with one line on stderr naming the file, and no output file.
#include <OpenImageIO/imageio.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int exit_code = -1;
  std::string out, err;
};

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

class Tool : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fresh_temp_dir(
        "tool_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    const SceneAndGBuffer demo = make_demo(64, 30);
    save_gbuffer(demo.gbuffer, path("g.exr"));
    save_scene(demo.scene, path("s.json"));
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  ToolRun run(const std::string& arguments) const {
    const std::string command = std::string(PHONGCL_TOOL_PATH) + " " + arguments + " >" +
                                path("stdout.txt") + " 2>" + path("stderr.txt");
    const int status = std::system(command.c_str());
    ToolRun result;
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.out = read_file(path("stdout.txt"));
    result.err = read_file(path("stderr.txt"));
    return result;
  }

  // Exit code 1, exactly one line on stderr that contains `mention`, and no output.
  void expect_bad_input(const std::string& arguments, const std::string& mention,
                        const std::string& output = "out.exr") const {
    const ToolRun result = run(arguments);
    EXPECT_EQ(result.exit_code, 1) << arguments << "\n" << result.err;
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_NE(result.err.find(mention), std::string::npos) << result.err;
    EXPECT_FALSE(fs::exists(path(output))) << arguments;
    for (const auto& entry : fs::directory_iterator(dir_)) {  // no temporary leftovers
      EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos);
    }
  }

  std::string render_args(const std::string& gbuffer, const std::string& scene,
                          const std::string& out = "out.exr") const {
    return "render --gbuffer " + gbuffer + " --scene " + scene + " --out " + path(out);
  }

  fs::path dir_;
};

TEST_F(Tool, RenderWritesTheSameImageAsTheLibrary) {
  const ToolRun result = run(render_args(path("g.exr"), path("s.json")) + " --aov");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const Image written = load_image(path("out.exr"));
  ASSERT_EQ(written.channels.size(), 12u);
  ShadeOptions options;
  options.aov = true;
  const Image expected =
      shared_context().shade(load_gbuffer(path("g.exr")), load_scene(path("s.json")), options);
  const ErrorStats error = compare_images(written, expected);
  EXPECT_EQ(error.max_absolute, 0);
}

TEST_F(Tool, DemoWritesAPngAndItsInputs) {
  const ToolRun result = run("demo --out " + path("demo.png") + " --gbuffer-out " +
                             path("demo_g.exr") + " --scene-out " + path("demo_s.json"));
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_GT(fs::file_size(path("demo.png")), 1000u);
  const ToolRun again = run(render_args(path("demo_g.exr"), path("demo_s.json"), "again.png"));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(read_file(path("demo.png")), read_file(path("again.png")));
}

TEST_F(Tool, LightTypeDemosRenderAgainFromTheirFilesWithTheirColourPasses) {
  for (const char* type : {"directional", "spot", "point"}) {
    const std::string name = std::string("light_") + type;
    const ToolRun result =
        run("demo --light-type " + std::string(type) + " --out " + path(name + ".png") +
            " --gbuffer-out " + path(name + "_g.exr") + " --scene-out " + path(name + "_s.json"));
    ASSERT_EQ(result.exit_code, 0) << result.err;
    // The G-buffer holds the DiffCol and GlossCol passes the scene names; render reads them.
    const ToolRun again =
        run(render_args(path(name + "_g.exr"), path(name + "_s.json"), name + "_again.png"));
    ASSERT_EQ(again.exit_code, 0) << again.err;
    EXPECT_EQ(read_file(path(name + ".png")), read_file(path(name + "_again.png"))) << type;
    const Scene scene = load_scene(path(name + "_s.json"));
    EXPECT_EQ(colour_passes_used(scene), (std::vector<std::string>{"DiffCol", "GlossCol"}));
    EXPECT_EQ(scene.lights.front().type, std::string(type) == "directional" ? LightType::directional
                                         : std::string(type) == "spot"      ? LightType::spot
                                                                            : LightType::point);
  }
}

TEST_F(Tool, BenchJsonHasTheSpecFieldsAndMeasuresTheError) {
  // With --mode, the one object of before; without, a table of rows (below).
  const ToolRun result = run("bench --synthetic 64x48 --lights 8 --repeat 2 --json --mode precise");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json report = nlohmann::json::parse(result.out);
  for (const char* key : {"pixels", "lights", "mode", "repeat", "seconds_median", "seconds_min",
                          "pixel_lights_per_second", "max_rel_error", "max_abs_error"}) {
    EXPECT_TRUE(report.contains(key)) << key;
  }
  EXPECT_EQ(report["pixels"], 64 * 48);
  EXPECT_EQ(report["lights"], 8);
  EXPECT_EQ(report["mode"], "precise");
  EXPECT_GT(report["pixel_lights_per_second"].get<double>(), 0);
  EXPECT_LE(report["max_rel_error"].get<double>(), 1e-5);
}

TEST_F(Tool, InfoListsADevice) {
  const ToolRun result = run("info");
  EXPECT_EQ(result.exit_code, 0);
  EXPECT_NE(result.out.find("device 0"), std::string::npos);
}

TEST_F(Tool, MissingGBufferIsNamed) {
  expect_bad_input(render_args(path("nope.exr"), path("s.json")), "nope.exr");
}

TEST_F(Tool, NonExrGBufferIsNamed) {
  std::ofstream(path("text.exr")) << "this is not an image\n";
  expect_bad_input(render_args(path("text.exr"), path("s.json")), "text.exr");
}

TEST_F(Tool, SceneThatIsNotJsonIsNamed) {
  std::ofstream(path("bad.json")) << "{ \"observer\": [0, 0, ";
  expect_bad_input(render_args(path("g.exr"), path("bad.json")), "bad.json");
}

TEST_F(Tool, SceneWithUnknownKeyIsNamed) {
  std::string scene = read_file(path("s.json"));
  scene.insert(scene.find('{') + 1, "\"obsrever\": [0, 0, 1],");
  std::ofstream(path("typo.json")) << scene;
  expect_bad_input(render_args(path("g.exr"), path("typo.json")), "obsrever");
}

TEST_F(Tool, MissingSceneIsNamed) {
  expect_bad_input(render_args(path("g.exr"), path("none.json")), "none.json");
}

TEST_F(Tool, UnknownModeIsNamed) {
  expect_bad_input(render_args(path("g.exr"), path("s.json")) + " --mode turbo", "turbo");
}

TEST_F(Tool, OutputDirectoryThatDoesNotExistIsNamed) {
  expect_bad_input(render_args(path("g.exr"), path("s.json"), "missing/out.exr"), "missing",
                   "missing/out.exr");
}

TEST_F(Tool, OutputEqualToAnInputIsRefusedAndTheInputIsKept) {
  const std::string before = read_file(path("g.exr"));
  const ToolRun result = run("render --gbuffer " + path("g.exr") + " --scene " + path("s.json") +
                             " --out " + path("g.exr"));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("g.exr"), std::string::npos);
  EXPECT_EQ(read_file(path("g.exr")), before);
}

TEST_F(Tool, MaterialIndexOutOfRangeNamesFileAndPixel) {
  Scene scene = load_scene(path("s.json"));
  scene.materials.resize(2);  // the demo G-buffer uses materials 0 to 9
  save_scene(scene, path("few.json"));
  expect_bad_input(render_args(path("g.exr"), path("few.json")), "g.exr");
}

TEST_F(Tool, MissingRequiredOptionIsAnError) {
  expect_bad_input("render --gbuffer " + path("g.exr") + " --out " + path("out.exr"), "--scene");
}

TEST_F(Tool, NoCommandPrintsTheHelp) {
  const ToolRun result = run("");
  EXPECT_EQ(result.exit_code, 0) << result.err;
  for (const char* command : {"demo", "render", "bench", "stress", "info"}) {
    EXPECT_NE(result.out.find(command), std::string::npos) << command << "\n" << result.out;
  }
}

TEST_F(Tool, AnUnknownCommandIsNamedWithTheOnesThatExist) {
  expect_bad_input("rendr --gbuffer g.exr", "unknown command 'rendr' (expected demo, render");
}

TEST_F(Tool, VersionAndDefaultsInTheHelp) {
  const ToolRun version = run("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.out.rfind("phongcl ", 0), 0u) << version.out;
  const ToolRun help = run("render --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("precise"), std::string::npos) << help.out;  // --mode's default
}

TEST_F(Tool, DeviceMayFollowTheCommand) {
  const ToolRun result = run("render --gbuffer " + path("g.exr") + " --scene " + path("s.json") +
                             " --out " + path("out.exr") + " --device 0");
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(result.out, "wrote " + path("out.exr") + "\n");
}

TEST_F(Tool, DeviceMayNameAPlatform) {
  const std::string selector = list_devices().front().selector;  // "pocl:0"
  const ToolRun result = run("--device " + selector + " render --gbuffer " + path("g.exr") +
                             " --scene " + path("s.json") + " --out " + path("out.exr"));
  EXPECT_EQ(result.exit_code, 0) << result.err;
  expect_bad_input("--device nosuch:0 render --gbuffer " + path("g.exr") + " --scene " +
                       path("s.json") + " --out " + path("o.exr"),
                   "device 'nosuch:0': no OpenCL platform's name starts with 'nosuch'", "o.exr");
}

TEST_F(Tool, FramesBackwardsSayWhatIsWrong) {
  expect_bad_input("render --gbuffer " + path("g.exr") + " --scene " + path("s.json") + " --out " +
                       path("o_%d.exr") + " --frames 5-1",
                   "FIRST (5) comes after LAST (1)", "o_5.exr");
}

TEST_F(Tool, AovWithAnEightBitOutputIsRefused) {
  expect_bad_input("render --gbuffer " + path("g.exr") + " --scene " + path("s.json") + " --out " +
                       path("out.png") + " --aov",
                   "--aov adds EXR channels", "out.png");
}

TEST_F(Tool, SequenceWithStatsAndLightCountDoesWhatASingleRenderDoes) {
  const ToolRun result =
      run("render --gbuffer " + path("g.exr") + " --scene " + path("s.json") + " --out " +
          path("o_%d.exr") + " --frames 1-2 --stats --aov lightcount");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  for (int frame : {1, 2}) {
    EXPECT_TRUE(fs::exists(path("o_" + std::to_string(frame) + ".exr.lightcount.png"))) << frame;
    EXPECT_NE(result.err.find("frame " + std::to_string(frame) + ": pixel-light pairs evaluated"),
              std::string::npos)
        << result.err;
  }
  EXPECT_NE(result.err.find("build "), std::string::npos) << result.err;  // its own stage
}

// phongcl bench without --mode: every mode on the same input in one table, the error of
// each the same as that of the library's own shade of the same synthetic scene.
constexpr const char* kSmallBench = "bench --synthetic 64x48 --lights 8 --repeat 3";

SceneAndGBuffer small_bench_input() {
  SyntheticOptions options;
  options.width = 64;
  options.height = 48;
  options.light_count = 8;
  return make_synthetic(options);
}

// The table's line of one mode, split at blanks ("" if it has none).
std::vector<std::string> table_row(const std::string& table, const std::string& mode) {
  std::istringstream lines(table);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind(mode + " ", 0) != 0) continue;
    std::istringstream words(line);
    std::vector<std::string> fields;
    for (std::string word; words >> word;) fields.push_back(word);
    return fields;
  }
  return {};
}

TEST_F(Tool, BenchWithoutModeTabulatesEveryModeWithItsBound) {
  const ToolRun result = run(kSmallBench);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("medians of 3 rounds"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("pairs: pixel-light pairs the kernel evaluated"), std::string::npos);
  for (const char* mode : {"reference", "precise", "fast"}) {
    const std::vector<std::string> row = table_row(result.out, mode);
    ASSERT_EQ(row.size(), 16u) << mode << "\n" << result.out;
    // median (min - max): min <= median <= max
    const double median = std::stod(row[1]), low = std::stod(row[2].substr(1)),
                 high = std::stod(row[4]);
    EXPECT_LE(low, median) << mode;
    EXPECT_LE(median, high) << mode;
    EXPECT_EQ(row.back(), std::string(mode) == "reference" ? "-" : "yes") << result.out;
  }
  const std::vector<std::string> precise = table_row(result.out, "precise");
  EXPECT_EQ(precise[precise.size() - 2], "1.0e-05") << result.out;  // its bound
}

TEST_F(Tool, BenchJsonWithoutModeHasARowPerModeAndTolerance) {
  const ToolRun result = run(std::string(kSmallBench) + " --json --tolerance 1e-3");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json table = nlohmann::json::parse(result.out);
  EXPECT_EQ(table["rounds"], 3);
  EXPECT_EQ(table["pixels"], 64 * 48);

  const SceneAndGBuffer input = small_bench_input();
  Context context;
  const Image reference = context.shade(input.gbuffer, input.scene, Mode::reference);
  std::vector<std::string> names;
  for (const nlohmann::json& row : table["rows"]) {
    const std::string name = row["name"];
    names.push_back(name);
    EXPECT_LE(row["seconds_shade_min"].get<double>(), row["seconds_shade_median"].get<double>());
    EXPECT_LE(row["seconds_shade_median"].get<double>(), row["seconds_shade_max"].get<double>());
    if (!row.contains("pairs_total")) continue;  // the Halide peer's rows
    ShadeOptions options;
    options.mode = parse_mode(row["mode"]);
    options.tolerance = row["tolerance"];
    options.collect_stats = true;
    Image image;
    const ShadeStats stats = context.shade(input.gbuffer, input.scene, options, image);
    const ErrorStats error = compare_images(image, reference);
    EXPECT_DOUBLE_EQ(row["max_rel_error"].get<double>(), error.max_relative) << name;
    EXPECT_DOUBLE_EQ(row["mean_rel_error"].get<double>(), error.mean_relative) << name;
    EXPECT_EQ(row["pairs_total"], stats.pairs_total) << name;
    EXPECT_EQ(row["pairs_evaluated"], stats.pairs_evaluated) << name;
    EXPECT_DOUBLE_EQ(row["bound"].get<double>(), mode_error_bound(options.mode) + options.tolerance)
        << name;
    EXPECT_EQ(row["holds"], error.max_relative <= row["bound"].get<double>()) << name;
    EXPECT_TRUE(row["holds"].get<bool>()) << name;
    EXPECT_GT(row["seconds_kernel_median"].get<double>(), 0) << name;
  }
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 5),
            (std::vector<std::string>{"reference", "precise", "fast", "precise, tolerance 0.001",
                                      "fast, tolerance 0.001"}));
}

// As the tool looks for it (without PHONGCL_PYTHON).
bool python_has_matplotlib() {
  return std::system("python3 -c 'import matplotlib' >/dev/null 2>&1") == 0 ||
         std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0;
}

// A PNG (its signature) that OpenImageIO reads as a picture of at least `side` pixels a side.
void expect_png_picture(const fs::path& file, int side) {
  const std::string bytes = read_file(file);
  ASSERT_GE(bytes.size(), 8u) << file;
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << file;
  auto in = OIIO::ImageInput::open(file.string());
  ASSERT_TRUE(in) << OIIO::geterror();
  EXPECT_GE(in->spec().width, side);
  EXPECT_GE(in->spec().height, side);
  std::vector<unsigned char> pixels(in->spec().image_bytes());
  ASSERT_TRUE(in->read_image(0, 0, 0, in->spec().nchannels, OIIO::TypeDesc::UINT8, pixels.data()));
  // Not one flat colour: points, axes and text were drawn.
  EXPECT_NE(std::count(pixels.begin(), pixels.end(), pixels[0]), std::ptrdiff_t(pixels.size()));
}

TEST_F(Tool, BenchPlotDrawsTimeAgainstError) {
  if (!python_has_matplotlib()) GTEST_SKIP() << "python3 with matplotlib is not installed";
  const ToolRun result = run(std::string(kSmallBench) + " --plot " + path("tve.png"));
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("wrote " + path("tve.png")), std::string::npos) << result.out;
  expect_png_picture(path("tve.png"), 400);
  for (const auto& entry : fs::directory_iterator(dir_)) {  // no partial files left
    EXPECT_EQ(entry.path().string().find(".partial"), std::string::npos) << entry.path();
  }
}

TEST_F(Tool, BenchPlotWithoutPythonSaysSoBeforeMeasuring) {
  // No python to draw with: one line, nothing measured (stdout empty), no picture.
  const ToolResult result = run_tool(std::string(kSmallBench) + " --plot " + path("tve.png"), dir_,
                                     "PHONGCL_PYTHON=/nonexistent/python3");
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_EQ(result.out, "");
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  EXPECT_NE(result.err.find("--plot needs python3 with matplotlib"), std::string::npos)
      << result.err;
  EXPECT_FALSE(fs::exists(path("tve.png")));
}

TEST_F(Tool, BenchWithModeAndSeveralTolerancesIsRefused) {
  expect_bad_input("bench --synthetic 16x16 --mode fast --tolerance 1e-3,1e-2",
                   "with --mode, give one --tolerance");
}

TEST_F(Tool, AnUnknownOptionIsNamedBeforeAMissingOne) {
  expect_bad_input("render --gbufer " + path("g.exr") + " --scene " + path("s.json") + " --out " +
                       path("out.exr"),
                   "unknown option '--gbufer'; did you mean --gbuffer?");
}

TEST(ShadeStats, TheWholeShadeHoldsEveryStage) {
  const SceneAndGBuffer input = small_bench_input();
  Context context;
  const ShadeStats stats = shade_stats(context, input.gbuffer, input.scene, {});
  const double host_stages =
      stats.seconds_cull + stats.seconds_build + stats.seconds_upload + stats.seconds_read_back;
  EXPECT_GT(stats.seconds_shade, 0);
  EXPECT_GE(stats.seconds_shade, host_stages);  // disjoint parts of the same call
  EXPECT_GE(stats.seconds_shade, stats.seconds_kernel);
}

}  // namespace
}  // namespace phongcl::testing
