// Per-device kernel settings (docs/tuning.md): the class defaults, the tuning file that can
// never fail a shade, the tuner, and every setting the tuner may choose keeping each mode's
// error bound.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <phongcl/tuning.hpp>
#include <thread>

#include "stress_checks.hpp"
#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

// Points the library at `path` for the test's lifetime, then back at no file.
class TuningFile {
 public:
  explicit TuningFile(const std::filesystem::path& path)
      : path_(path.string()), previous_(tuning_file()) {
    set_tuning_file(path_);
  }
  ~TuningFile() { set_tuning_file(previous_); }
  TuningFile(const TuningFile&) = delete;
  TuningFile& operator=(const TuningFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string previous_;
};

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

// A tuning file with one entry for `device` (its identity as the library records it).
nlohmann::json file_with_entry(const DeviceInfo& device, const KernelSettings& precise,
                               const KernelSettings& fast, const std::string& driver) {
  nlohmann::json entry = {{"platform", device.platform},
                          {"device", device.name},
                          {"driver", driver},
                          {"library", PHONGCL_VERSION},
                          {"isa", "avx2"},
                          {"precise",
                           {{"pixels_per_work_item", precise.pixels_per_work_item},
                            {"work_group_size", precise.work_group_size}}},
                          {"fast",
                           {{"pixels_per_work_item", fast.pixels_per_work_item},
                            {"work_group_size", fast.work_group_size}}}};
  return {{"phongcl_tuning", 1}, {"devices", {entry}}};
}

TEST(Tuning, WithoutAFileADeviceRunsItsClassDefaults) {
  const TuningFile file("");  // none
  const DeviceInfo& device = shared_context().device();
  const DeviceSettings settings = settings_for(device);
  const DeviceSettings defaults = default_settings(isa_class_of(device));
  EXPECT_EQ(settings.precise, defaults.precise);
  EXPECT_EQ(settings.fast, defaults.fast);
  EXPECT_EQ(settings.source, "defaults for " + to_string(isa_class_of(device)));
  EXPECT_TRUE(device.is_cpu ? isa_class_of(device) != IsaClass::unknown
                            : isa_class_of(device) == IsaClass::unknown);
}

TEST(Tuning, AStoredEntryForThisDeviceDriverAndLibraryIsUsedByEveryNewContext) {
  const std::filesystem::path dir = fresh_temp_dir("tuning_entry");
  const TuningFile file(dir / "tuning.json");
  const DeviceInfo& device = shared_context().device();
  write_text(file.path(), file_with_entry(device, {8, 32}, {4, 128}, device.driver_version).dump());
  Context context(device.index);
  EXPECT_EQ(context.settings().precise, (KernelSettings{8, 32}));
  EXPECT_EQ(context.settings().fast, (KernelSettings{4, 128}));
  EXPECT_EQ(context.settings().source, "tuned: " + file.path());
  // The settings change how the work is cut, never the image's size or channels.
  const SceneAndGBuffer input = make_synthetic({40, 24, 3});
  const Image image = context.shade(input.gbuffer, input.scene);
  EXPECT_EQ(image.width, 40);
  EXPECT_EQ(image.planes.size(), 3u * 40 * 24);
  std::filesystem::remove_all(dir);
}

// Each bad file gives the class defaults, a working shade and one warning line.
TEST(Tuning, ACorruptTruncatedStaleOrOutOfRangeFileGivesTheDefaultsAndOneWarning) {
  const DeviceInfo& device = shared_context().device();
  const DeviceSettings defaults = default_settings(isa_class_of(device));
  const std::string good = file_with_entry(device, {8, 32}, {8, 32}, device.driver_version).dump();
  const std::vector<std::pair<std::string, std::string>> files = {
      {"garbage", "\x01\x02 not json"},
      {"truncated", good.substr(0, good.size() / 2)},
      {"other_format", R"({"phongcl_tuning": 99, "devices": []})"},
      {"out_of_range", file_with_entry(device, {7, 32}, {8, 32}, device.driver_version).dump()},
      {"stale_driver", file_with_entry(device, {8, 32}, {8, 32}, "another driver").dump()},
      {"empty", ""}};
  const std::filesystem::path dir = fresh_temp_dir("tuning_bad");
  const SceneAndGBuffer input = make_synthetic({32, 16, 2});
  for (const auto& [name, text] : files) {
    SCOPED_TRACE(name);
    const std::string path = (dir / (name + ".json")).string();
    write_text(path, text);
    const TuningFile file(path);
    ::testing::internal::CaptureStderr();
    Context context(device.index);
    Context second(device.index);  // the same file again: no second warning
    const std::string warnings = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(context.settings().precise, defaults.precise);
    EXPECT_EQ(context.settings().fast, defaults.fast);
    EXPECT_EQ(std::count(warnings.begin(), warnings.end(), '\n'), 1) << warnings;
    EXPECT_NE(warnings.find("phongcl: warning: tuning file " + path), std::string::npos)
        << warnings;
    EXPECT_NE(warnings.find("defaults"), std::string::npos) << warnings;
    EXPECT_NO_THROW(context.shade(input.gbuffer, input.scene));
  }
  std::filesystem::remove_all(dir);
}

TEST(Tuning, AMissingFileOrDirectoryIsNotAWarning) {
  const std::filesystem::path dir = fresh_temp_dir("tuning_missing");
  const TuningFile file(dir / "no" / "such" / "tuning.json");
  ::testing::internal::CaptureStderr();
  Context context(shared_context().device().index);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(context.settings().source.rfind("defaults for ", 0), 0u);
  std::filesystem::remove_all(dir);
}

TuneOptions small_tune() {
  TuneOptions options;
  options.rounds = 1;
  options.width = 48;
  options.height = 32;
  options.light_count = 4;
  return options;
}

TEST(Tuning, TheTunerMeasuresEveryCandidateAndStoresWhatNewContextsThenUse) {
  const std::filesystem::path dir = fresh_temp_dir("tuning_tune");
  const TuningFile file(dir / "cache" / "phongcl" / "tuning.json");  // directories made
  const int index = shared_context().device().index;
  const TuneResult result = tune_device(index, small_tune());
  // 3 widths x 4 work-group sizes x 2 modes, each timed, the class default among them.
  ASSERT_EQ(result.candidates.size(), 24u);
  int defaults = 0;
  for (const TuneCandidate& c : result.candidates) {
    EXPECT_GT(c.seconds_median, 0);
    defaults += c.is_default;
  }
  EXPECT_EQ(defaults, 2);
  Context context(index);
  EXPECT_EQ(context.settings().precise, result.chosen.precise);
  EXPECT_EQ(context.settings().fast, result.chosen.fast);
  EXPECT_EQ(context.settings().source, "tuned: " + file.path());
  std::filesystem::remove_all(dir);
}

TEST(Tuning, TwoTunersAtOnceLeaveOneValidFileThatKeepsOtherDevicesEntries) {
  const std::filesystem::path dir = fresh_temp_dir("tuning_race");
  const TuningFile file(dir / "tuning.json");
  DeviceInfo other = shared_context().device();
  other.name = "another device";
  write_text(file.path(), file_with_entry(other, {8, 16}, {8, 16}, "1.0").dump());
  const int index = shared_context().device().index;
  std::thread first([&] { tune_device(index, small_tune()); });
  std::thread second([&] { tune_device(index, small_tune()); });
  first.join();
  second.join();
  std::ifstream in(file.path());
  const nlohmann::json stored = nlohmann::json::parse(in);
  ASSERT_EQ(stored.at("devices").size(), 2u) << stored.dump();
  EXPECT_EQ(stored["devices"][0]["device"], "another device");
  EXPECT_EQ(stored["devices"][1]["device"], shared_context().device().name);
  std::filesystem::remove_all(dir);
}

TEST(Tuning, AFileThatCannotBeWrittenFailsTheTuneWithOneClearError) {
  const std::filesystem::path dir = fresh_temp_dir("tuning_unwritable");
  write_text((dir / "a_file").string(), "x");
  const TuningFile file(dir / "a_file" / "tuning.json");  // its directory is a file
  try {
    tune_device(shared_context().device().index, small_tune());
    FAIL() << "no error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(file.path()), std::string::npos) << error.what();
  }
  // Shades are unaffected.
  const SceneAndGBuffer input = make_synthetic({16, 16, 1});
  Context context(shared_context().device().index);
  EXPECT_NO_THROW(context.shade(input.gbuffer, input.scene));
  std::filesystem::remove_all(dir);
}

// Every width the tuner may choose keeps each mode's bound on the stress suite (the
// work-group size changes how the work is shared out, not what a work-item computes).
class StressAcrossSettings : public ::testing::TestWithParam<KernelSettings> {};

TEST_P(StressAcrossSettings, EveryBoundedCaseStaysWithinItsModesBound) {
  Context context(shared_context().device().index);
  DeviceSettings settings = context.settings();
  settings.precise = settings.fast = GetParam();
  context.use_settings(settings);
  for (const StressCase& c : stress_suite()) {
    SCOPED_TRACE(c.family + ": " + c.name);
    expect_stress_bounds(context, c, shared_context().shade(c.gbuffer, c.scene, Mode::reference));
  }
}

INSTANTIATE_TEST_SUITE_P(Candidates, StressAcrossSettings,
                         // 16 pixels: the stress suite itself (the default).
                         ::testing::Values(KernelSettings{4, 16}, KernelSettings{8, 128}),
                         [](const ::testing::TestParamInfo<KernelSettings>& candidate) {
                           return std::to_string(candidate.param.pixels_per_work_item) +
                                  "_pixels_x_" + std::to_string(candidate.param.work_group_size);
                         });

TEST(Tuning, InfoAndBenchJsonNameTheIsaClassAndTheSettingsInUse) {
  const std::filesystem::path dir = fresh_temp_dir("tuning_tool");
  const ToolResult info = run_tool("info", dir);
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const DeviceSettings settings = shared_context().settings();
  EXPECT_NE(info.out.find("ISA class " + to_string(settings.isa)), std::string::npos) << info.out;
  const ToolResult bench =
      run_tool("bench --synthetic 32x32 --lights 2 --repeat 1 --mode precise --json", dir);
  ASSERT_EQ(bench.exit_code, 0) << bench.err;
  const nlohmann::json out = nlohmann::json::parse(bench.out);
  EXPECT_EQ(out.at("isa_class"), to_string(settings.isa));
  EXPECT_EQ(out.at("kernel_settings").at("pixels_per_work_item"),
            settings.precise.pixels_per_work_item);
  EXPECT_FALSE(out.at("kernel_settings").at("source").get<std::string>().empty());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace phongcl::testing
