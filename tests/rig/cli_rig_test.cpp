// multiscope rig, simulate and calibrate, run as processes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "common/cli_fixture.h"

namespace multiscope::testing {
namespace {

namespace fs = std::filesystem;

using RigCli = CliTest;

TEST_F(RigCli, ShowJsonHasEveryView) {
  const CliResult r = run({"rig", "show", "--rig", "paper", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["views"].size(), 3u);
  EXPECT_NEAR(j["views"][0]["um_per_px"].get<double>(), 14.39, 1e-9);
  EXPECT_DOUBLE_EQ(j["views"][2]["zoom"].get<double>(), 3.0);
  EXPECT_EQ(j["reference_view"], "high");
}

TEST_F(RigCli, WriteThenLoadTheFile) {
  const std::string f = (dir_ / "rig.json").string();
  ASSERT_EQ(run({"rig", "write", "--rig", "realistic", "--out", f}).code, 0);
  const CliResult r = run({"rig", "show", "--rig", f, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["simulator"], "realistic");
}

TEST_F(RigCli, SimulateWritesFramesAndTruth) {
  const std::string out = (dir_ / "sim").string();
  const CliResult r =
      run({"simulate", "--rig", "realistic", "--frames", "2", "--out", out, "--motion", "sine", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 2);
  for (const char* f : {"low_0000.png", "mid_0001.png", "high_0001.png", "truth_0000.json", "truth_0001.json"})
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  const auto truth = nlohmann::json::parse(slurp(fs::path(out) / "truth_0001.json"));
  EXPECT_EQ(truth["objects"].size(), 3u);  // two ICs and the gripper
}

TEST_F(RigCli, CalibrateRealisticWithinTargetsAndWritesTheRig) {
  const std::string f = (dir_ / "calibrated.json").string();
  const CliResult r = run({"calibrate", "--rig", "realistic", "--out", f, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["views"].size(), 3u);
  for (const auto& v : j["views"]) {
    for (const char* k : {"zoom", "um_per_px", "rotation_deg", "center_px", "residual_px", "scale_error_pct",
                          "rotation_error_deg", "center_error_px"})
      EXPECT_TRUE(v.contains(k)) << k;
    EXPECT_LE(std::abs(v["scale_error_pct"].get<double>()), 0.02);
    EXPECT_LE(std::abs(v["rotation_error_deg"].get<double>()), 0.01);
    EXPECT_LE(v["center_error_px"].get<double>(), 0.2);
  }
  const CliResult shown = run({"rig", "show", "--rig", f, "--json"});
  ASSERT_EQ(shown.code, 0) << shown.err;
  EXPECT_TRUE(nlohmann::json::parse(shown.out)["views"][0]["calibrated"].get<bool>());
}

TEST_F(RigCli, BadInputIsOneLineAndExitTwo) {
  expect_input_error({"rig", "show", "--rig", "nonesuch"}, "nonesuch");
  expect_input_error({"simulate", "--frames", "0"}, "--frames");
  expect_input_error({"simulate", "--motion", "zigzag"}, "--motion");
  std::ofstream(dir_ / "bad.json") << "{\"format\": \"multiscope-rig\", \"version\": 1, \"cameras\": [], \"x\": 1}";
  expect_input_error({"calibrate", "--rig", (dir_ / "bad.json").string()}, "unknown key 'x'");
  std::ofstream(dir_ / "broken.json") << "{ not json";
  expect_input_error({"rig", "show", "--rig", (dir_ / "broken.json").string()}, "not valid JSON");
}

}  // namespace
}  // namespace multiscope::testing
