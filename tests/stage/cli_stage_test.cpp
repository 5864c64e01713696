// `multiscope stage ...` and `multiscope devices` through the binary, against
// the emulators: the JSON shapes, exit 2 for bad input (a bad URI, a target
// outside travel), exit 1 with one stderr line naming the controller's code
// and meaning for a device failure.
#include <gtest/gtest.h>

#include <fstream>

#include "common/cli_runner.h"
#include "emulator_process.h"

namespace multiscope::testing {
namespace {

class StageCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("multiscope-stage-cli-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
            "-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    for (auto* e : {pi_.get(), zaber_.get()}) {
      if (e) {
        EXPECT_EQ(e->status().at("violations").get<long>(), 0);
      }
    }
    pi_.reset();
    zaber_.reset();
    std::filesystem::remove_all(dir_);
  }
  std::string pi_serial(std::vector<std::string> args = {}) {
    pi_ = std::make_unique<EmulatorProcess>("pi-gcs", dir_ / "pi", args);
    return "pi-gcs:serial://" + pi_->link();
  }
  std::string zaber_tcp(std::vector<std::string> args = {}) {
    zaber_ = std::make_unique<EmulatorProcess>("zaber", dir_ / "zaber", args);
    return "zaber:tcp://127.0.0.1:" + std::to_string(zaber_->tcp_port()) +
           "?um_per_step=0.1&axes=1:1,1:2,1:3&origin_um=2000,2000,0";
  }
  CliResult stage(const std::string& action, const std::string& uri, std::vector<std::string> more = {}) {
    std::vector<std::string> args = {"stage", action, "--stage", uri};
    args.insert(args.end(), more.begin(), more.end());
    return run_cli(args, dir_);
  }
  std::filesystem::path dir_;
  std::unique_ptr<EmulatorProcess> pi_, zaber_;
};

TEST_F(StageCliTest, InfoPositionHomeMoveAndStopOnEachEmulator) {
  for (const std::string& uri : {pi_serial(), zaber_tcp()}) {
    CliResult r = stage("info", uri, {"--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("driver"), uri.substr(0, uri.find(':')));
    EXPECT_FALSE(j.at("id").get<std::string>().empty());
    EXPECT_TRUE(j.at("axes").contains("x"));
    EXPECT_EQ(j.at("travel_um").at("x").at(1).get<double>(), 2000);
    EXPECT_EQ(j.at("max_speed_um_s").get<double>(), 1000);

    r = stage("position", uri, {"--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    j = nlohmann::json::parse(r.out);
    EXPECT_NEAR(j.at("position_um").at("y").get<double>(), -200, 0.01);

    r = stage("move", uri, {"--x-um", "100", "--json"});  // not referenced yet
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.err.find("home"), std::string::npos) << r.err;

    r = stage("home", uri, {"--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out).at("result"), "done");

    r = stage("move", uri, {"--x-um", "150", "--y-um", "-75.5", "--speed-um-s", "800", "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("result"), "done");
    EXPECT_NEAR(j.at("position_um").at("x").get<double>(), 150, 0.1);
    EXPECT_NEAR(j.at("position_um").at("y").get<double>(), -75.5, 0.1);
    EXPECT_GT(j.at("time_s").get<double>(), 0);

    r = stage("move", uri, {"--x-um", "-50", "--relative", "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NEAR(nlohmann::json::parse(r.out).at("position_um").at("x").get<double>(), 100, 0.1);

    r = stage("stop", uri, {"--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out).at("result"), "stopped");
  }
}

TEST_F(StageCliTest, BadInputIsExitTwo) {
  const std::string uri = pi_serial({"--referenced"});
  CliResult r = stage("move", uri, {"--x-um", "2200", "--json"});  // inside the rig, outside the controller
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("outside the travel [-2000, 2000]"), std::string::npos) << r.err;
  r = stage("move", uri, {"--x-um", "10", "--speed-um-s", "5000"});
  EXPECT_EQ(r.code, 2) << r.err;
  r = stage("position", "pi-gcs:tcp://127.0.0.1:99999");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("port '99999'"), std::string::npos) << r.err;
  r = stage("position", "zaber:serial:///dev/ttyUSB0");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("um_per_step"), std::string::npos) << r.err;
  r = stage("info", uri, {"--x-um", "3"});
  EXPECT_EQ(r.code, 2) << r.err;
}

TEST_F(StageCliTest, ADeviceFailureIsExitOneWithOneLineNamingTheCodeAndMeaning) {
  const std::string pi = pi_serial({"--referenced"});
  pi_->control("error 7");
  CliResult r = stage("move", pi, {"--x-um", "10", "--json"});
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("PI error 7 (Position out of limits)"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;

  pi_->control("busy-forever");
  r = stage("move", pi, {"--x-um", "20", "--timeout-s", "1"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("timed_out"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("MOV 1 0.020000"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;

  const std::string zaber = zaber_tcp({"--referenced"});
  zaber_->control("reject DRIVERDISABLED");
  r = stage("move", zaber, {"--x-um", "10"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("DRIVERDISABLED (the driver is disabled"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;

  zaber_->control("no-reply on");
  r = stage("position", zaber, {"--json"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("zaber tcp://127.0.0.1:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no reply to '/1 0"), std::string::npos) << r.err;

  r = stage("position", "pi-gcs:serial://" + (dir_ / "no-such-tty").string());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("no-such-tty"), std::string::npos) << r.err;
}

TEST_F(StageCliTest, TheRigsStageDriverIsTheDefaultAndIsChecked) {
  const std::string uri = zaber_tcp({"--referenced"});
  ASSERT_EQ(run_cli({"rig", "write", "--rig", "paper", "--out", (dir_ / "rig.json").string()}, dir_).code, 0);
  auto j = nlohmann::json::parse(slurp(dir_ / "rig.json"));
  j["stage"]["driver"] = uri;
  std::ofstream(dir_ / "rig.json") << j.dump(2);
  CliResult r = run_cli({"stage", "info", "--rig", (dir_ / "rig.json").string(), "--json"}, dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out).at("driver"), "zaber");
  j["stage"]["driver"] = "zaber:tcp://127.0.0.1";
  std::ofstream(dir_ / "rig.json") << j.dump(2);
  r = run_cli({"stage", "info", "--rig", (dir_ / "rig.json").string()}, dir_);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("rig.json.stage.driver: stage URI 'zaber:tcp://127.0.0.1': zaber:tcp:// needs a port"),
            std::string::npos)
      << r.err;
}

TEST_F(StageCliTest, TheSimulatedStageMovesToo) {
  const CliResult r = run_cli({"stage", "move", "--stage", "sim", "--x-um", "100", "--json"}, dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j.at("position_um").at("x").get<double>(), 100, 0.01);
}

TEST_F(StageCliTest, DevicesListsSerialPortsAndCameras) {
  const CliResult r = run_cli({"devices", "--json"}, dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.at("serial_ports").is_array());
  for (const auto& p : j["serial_ports"]) {
    EXPECT_EQ(p.at("name").get<std::string>().rfind("/dev/", 0), 0u) << p.dump();
    EXPECT_TRUE(p.contains("transport"));
  }
  EXPECT_TRUE(j.at("cameras").is_array());
}

}  // namespace
}  // namespace multiscope::testing
