// multiscope experiment, run as a process: JSON keys, plots, errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "common/cli_fixture.h"

namespace multiscope::testing {
namespace {

namespace fs = std::filesystem;

class ExperimentCli : public CliTest {
 protected:
  CliResult run(const std::vector<std::string>& args) const override {
    std::vector<std::string> a = args;
    a.insert(a.begin(), "experiment");
    return run_cli(a, dir_);
  }
  nlohmann::json run_json(std::vector<std::string> a) const {
    a.push_back("--json");
    a.push_back("--out");
    a.push_back((dir_ / "out").string());
    const CliResult r = run(a);
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  }
  static bool is_png(const fs::path& p) { return slurp(p).rfind("\x89PNG", 0) == 0; }
};

TEST_F(ExperimentCli, Table2KeysAndPlot) {
  const auto j = run_json({"table2", "--rig", "paper", "--frames", "2"});
  ASSERT_EQ(j["views"].size(), 3u);
  for (const auto& v : j["views"])
    for (const char* k : {"zoom", "distance_px", "ratio", "ratio_error_pct"}) EXPECT_TRUE(v.contains(k)) << k;
  EXPECT_DOUBLE_EQ(j["views"][2]["zoom"].get<double>(), 3.0);
  EXPECT_NEAR(j["views"][2]["ratio"].get<double>(), 3.0, 0.003);
  EXPECT_TRUE(is_png(dir_ / "out" / "table2.png"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "table2.json"));
}

TEST_F(ExperimentCli, Table3KeysSamplesAndPlot) {
  const auto j = run_json({"table3", "--rig", "paper", "--cycles", "1"});
  ASSERT_EQ(j["views"].size(), 3u);
  for (const auto& v : j["views"]) {
    for (const char* k : {"zoom", "moving_distance_px", "ratio", "ratio_error_pct", "frames", "lost_frames"})
      EXPECT_TRUE(v.contains(k)) << k;
    EXPECT_EQ(v["frames"].get<int>(), 120);
  }
  EXPECT_NEAR(j["views"][0]["moving_distance_px"].get<double>(), 69.49, 0.1);
  EXPECT_TRUE(is_png(dir_ / "out" / "table3.png"));
  EXPECT_EQ(count_lines(slurp(dir_ / "out" / "table3_samples.csv")), 121);
}

TEST_F(ExperimentCli, RecognitionAndServoKeys) {
  const auto r = run_json({"recognition", "--rig", "paper", "--random-angles", "2", "--sweep-step", "90"});
  EXPECT_EQ(r["angles"].get<int>(), 6);
  for (const auto& v : r["views"])
    for (const char* k : {"zoom", "rate_pct", "worst_angle_deg"}) EXPECT_TRUE(v.contains(k)) << k;
  EXPECT_TRUE(is_png(dir_ / "out" / "recognition.png"));
  const auto s = run_json({"servo", "--rig", "paper", "--runs", "2"});
  for (const char* k : {"runs", "succeeded", "median_time_s", "max_residual_px", "max_residual_um"})
    EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s["runs"].get<int>(), 2);
  EXPECT_EQ(s["succeeded"].get<int>(), 2);
  EXPECT_TRUE(is_png(dir_ / "out" / "servo.png"));
}

TEST_F(ExperimentCli, AssemblyKeysAndPlot) {
  const auto j = run_json({"assembly", "--rig", "paper", "--runs", "1"});
  for (const char* k : {"runs", "succeeded", "placement_error_um", "angle_error_deg", "cycle_s", "failures"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["runs"].get<int>(), 1);
  for (const char* k : {"median", "max"}) EXPECT_TRUE(j["placement_error_um"].contains(k)) << k;
  ASSERT_EQ(j["list"].size(), 1u);
  EXPECT_FALSE(j["list"][0]["legs"].empty());
  EXPECT_FALSE(j["list"][0]["executed_path"].empty());
  EXPECT_TRUE(is_png(dir_ / "out" / "assembly.png"));
}

TEST_F(ExperimentCli, TextTableShowsThePaperBeside) {
  const CliResult r = run({"table2", "--rig", "paper", "--frames", "1", "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("383.237"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("paper"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(ExperimentCli, BadInputIsOneLineAndExit2) {
  expect_input_error({"tableX"}, "unknown experiment 'tableX'");
  expect_input_error({"servo", "--runs", "0"}, "--runs");
  expect_input_error({"table2", "--calibrate", "maybe"}, "maybe");
  expect_input_error({"table2", "--rig", (dir_ / "missing.json").string()}, "missing.json");
}

}  // namespace
}  // namespace multiscope::testing

namespace multiscope::testing {
namespace {

using DemoCli = CliTest;

TEST_F(DemoCli, CentresTheIcFromTheDatabaseAndTracksEverything) {
  const std::string out = (dir_ / "demo").string(), db = (dir_ / "parts.sqlite").string();
  const CliResult r = run({"demo", "--rig", "paper", "--cycles", "1", "--out", out, "--db", db, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["servo"]["succeeded"].get<bool>());
  EXPECT_LE(j["servo"]["true_residual_px"].get<double>(), 0.5);
  ASSERT_EQ(j["tracking"]["targets"].size(), 3u);
  for (const auto& t : j["tracking"]["targets"]) EXPECT_EQ(t["tracked_frames"], t["frames"]) << t["name"];
  EXPECT_GE(j["tracking"]["targets"][0]["handoffs"].get<int>(), 1);
  for (const char* f : {"views_centred.png", "views_end.png", "demo.png", "demo.json"})
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / f)) << f;
  EXPECT_TRUE(std::filesystem::exists(db));  // the IC was taught into the database
  // It ends with one pick and place, scored against the truth.
  const auto& a = j["assembly"];
  std::cout << "[ figures  ] demo pick and place (paper): " << a.dump() << "\n";
  EXPECT_EQ(a["runs"], 1);
  EXPECT_EQ(a["succeeded"], 1) << a.dump();
  EXPECT_LE(a["placement_error_um"]["max"].get<double>(), 5.0);
  EXPECT_LE(a["angle_error_deg"]["max"].get<double>(), 0.5);
}

// The realistic rig: the high zoom's 250 um depth of field blurs the IC's
// top, 300 um above the plate, until the demo focuses it.
TEST_F(DemoCli, FocusesTheCentredIcOnTheRealisticRig) {
  const std::string out = (dir_ / "demo").string(), db = (dir_ / "parts.sqlite").string();
  const CliResult r = run({"demo", "--cycles", "0", "--out", out, "--db", db, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["servo"]["succeeded"].get<bool>());
  const auto& f = j["focus"];
  std::cout << "[ figures  ] demo focus: " << f.dump() << "\n";
  ASSERT_TRUE(f["succeeded"].get<bool>()) << f["reason"];
  EXPECT_LE(std::abs(f["error_um"].get<double>()), 5.0);
  EXPECT_LE(f["frames"].get<int>(), 20);
  EXPECT_NEAR(f["z_um"].get<double>(), 300, 5);  // the IC's top, 300 um above the plate
  EXPECT_GT(f["high_score_before"].get<double>(), 0);
  // Issue 14: after selective FOV and focus the IC scores >= 95 in the high zoom.
  EXPECT_GE(f["high_score_after"].get<double>(), 95);
}

TEST_F(DemoCli, BadInputIsOneLineAndExit2) {
  expect_input_error({"demo", "--cycles", "-1", "--out", (dir_ / "o").string()}, "--cycles");
  expect_input_error({"demo", "--calibrate", "maybe", "--out", (dir_ / "o").string()}, "maybe");
  expect_input_error({"demo", "--rig", (dir_ / "nope.json").string(), "--out", (dir_ / "o").string()}, "nope.json");
  const std::string bad_db = (dir_ / "foreign.sqlite").string();
  { std::ofstream(bad_db) << "not a database"; }
  expect_input_error({"demo", "--rig", "paper", "--db", bad_db, "--out", (dir_ / "o").string()}, "foreign.sqlite");
}

}  // namespace
}  // namespace multiscope::testing
