// The accuracy bounds of docs/model.md, accuracy on adversarial inputs (phongcl::stress_cases),
// and the device reference held against the independent C++ model on the same inputs.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "reference_model.hpp"
#include "stress_checks.hpp"
#include "test_helpers.hpp"
#include "tool_run.hpp"

namespace phongcl::testing {
namespace {

class Stress : public ::testing::TestWithParam<std::size_t> {};

TEST_P(Stress, EveryModeMeetsItsBoundAndTheReferenceMatchesTheModel) {
  const StressCase& c = stress_suite()[GetParam()];
  SCOPED_TRACE(c.family + ": " + c.name);
  const Image truth = shared_context().shade(c.gbuffer, c.scene, Mode::reference);
  const ErrorStats model = compare_images(truth, reference_shade(c.gbuffer, c.scene));
  EXPECT_LE(model.max_relative, relative_bound(Mode::reference));
  EXPECT_EQ(model.non_finite, 0u);
  expect_stress_bounds(shared_context(), c, truth);
}

INSTANTIATE_TEST_SUITE_P(Cases, Stress, ::testing::Range(std::size_t{0}, stress_suite().size()),
                         stress_test_name);

TEST(Stress, TheToolPrintsEveryCaseInBothModesAndExitsZero) {
  const std::filesystem::path dir = fresh_temp_dir("stress_tool");
  const ToolResult result = run_tool("stress --json", dir);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json rows = nlohmann::json::parse(result.out);
  ASSERT_EQ(rows.size(), 2 * stress_suite().size());
  for (const nlohmann::json& row : rows) {
    EXPECT_NE(row["result"], "FAIL") << row.dump();
    for (const char* key : {"max_rel_error", "mean_rel_error", "max_ulps"}) {
      EXPECT_TRUE(row.contains(key)) << key;
    }
  }
}

}  // namespace
}  // namespace phongcl::testing
