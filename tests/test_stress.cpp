// The accuracy bounds of docs/model.md, accuracy on adversarial inputs (phongcl::stress_cases),
// and the device reference held against the independent C++ model on the same inputs.
#include <cctype>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "reference_model.hpp"
#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

const std::vector<StressCase>& cases() {
  static const std::vector<StressCase> all = stress_cases();
  return all;
}

class Stress : public ::testing::TestWithParam<std::size_t> {};

TEST_P(Stress, EveryModeMeetsItsBoundAndTheReferenceMatchesTheModel) {
  const StressCase& c = cases()[GetParam()];
  SCOPED_TRACE(c.family + ": " + c.name);
  const Image truth = shared_context().shade(c.gbuffer, c.scene, Mode::reference);
  const ErrorStats model = compare_images(truth, reference_shade(c.gbuffer, c.scene));
  EXPECT_LE(model.max_relative, relative_bound(Mode::reference));
  EXPECT_EQ(model.non_finite, 0u);
  for (Mode mode : {Mode::precise, Mode::fast}) {
    const ErrorStats error =
        compare_images(shared_context().shade(c.gbuffer, c.scene, mode), truth);
    EXPECT_EQ(error.non_finite, 0u) << to_string(mode);
    if (c.bounded) {
      EXPECT_LE(error.max_relative, mode_error_bound(mode))
          << to_string(mode) << " worst pixel " << error.worst_pixel << " " << error.worst_channel;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, Stress, ::testing::Range(std::size_t{0}, cases().size()),
                         [](const ::testing::TestParamInfo<std::size_t>& param_info) {
                           std::string name = cases()[param_info.param].family + "_" +
                                              std::to_string(param_info.param);
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

TEST(Stress, TheToolPrintsEveryCaseInBothModesAndExitsZero) {
  const std::filesystem::path dir = fresh_temp_dir("stress_tool");
  const ToolResult result = run_tool("stress --json", dir);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json rows = nlohmann::json::parse(result.out);
  ASSERT_EQ(rows.size(), 2 * cases().size());
  for (const nlohmann::json& row : rows) {
    EXPECT_NE(row["result"], "FAIL") << row.dump();
    for (const char* key : {"max_rel_error", "mean_rel_error", "max_ulps"}) {
      EXPECT_TRUE(row.contains(key)) << key;
    }
  }
}

}  // namespace
}  // namespace phongcl::testing
