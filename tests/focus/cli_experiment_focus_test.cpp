// multiscope experiment focus, run as a process: the autofocus runs, the
// heights against the truth, Table 2 in focus, the PNGs; bad input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "common/cli_fixture.h"

namespace multiscope::testing {
namespace {

namespace fs = std::filesystem;

class FocusExperimentCli : public CliTest {
 protected:
  CliResult run(const std::vector<std::string>& args) const override {
    std::vector<std::string> a = args;
    a.insert(a.begin(), "experiment");
    return run_cli(a, dir_);
  }
  static bool is_png(const fs::path& p) { return slurp(p).rfind("\x89PNG", 0) == 0; }
};

TEST_F(FocusExperimentCli, AutofocusHeightsTable2AndPictures) {
  const CliResult r =
      run({"focus", "--rig", "realistic", "--runs", "3", "--json", "--quiet", "--out", (dir_ / "out").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const nlohmann::json& a = j["autofocus"];
  for (const char* k : {"runs", "max_error_um", "median_frames", "max_frames"}) EXPECT_TRUE(a.contains(k)) << k;
  EXPECT_EQ(a["runs"].get<int>(), 3);
  EXPECT_EQ(a["succeeded"].get<int>(), 3);
  EXPECT_LE(a["max_error_um"].get<double>(), 5.0);
  EXPECT_LE(a["max_frames"].get<double>(), 20);
  ASSERT_EQ(j["heights"].size(), 2u);
  for (const auto& h : j["heights"]) {
    for (const char* k : {"surface", "measured_um", "truth_um", "error_um"}) EXPECT_TRUE(h.contains(k)) << k;
    EXPECT_LE(std::abs(h["error_um"].get<double>()), 10.0) << h["surface"];
  }
  EXPECT_EQ(j["heights"][0]["surface"], "IC top");
  EXPECT_EQ(j["heights"][1]["surface"], "plate");
  EXPECT_NEAR(j["table2_in_focus"]["stage_z_um"].get<double>(), 300, 5);
  EXPECT_TRUE(j["table2_in_focus"]["high_ratio_error_pct"].is_number());
  EXPECT_TRUE(is_png(dir_ / "out" / "focus_height_map.png"));
  EXPECT_TRUE(is_png(dir_ / "out" / "focus_all_in_focus.png"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "focus.json"));
}

TEST_F(FocusExperimentCli, BadInputIsOneLineAndExit2) {
  expect_input_error({"focus", "--runs", "0"}, "--runs");
  expect_input_error({"focuss"}, "unknown experiment 'focuss'");
}

}  // namespace
}  // namespace multiscope::testing
