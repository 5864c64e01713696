// `multiscope record` through the binary: the simulator's cameras recorded
// with the stage position, a recording recorded again from its replay, a
// file-size limit that ends the run with exit 1 and readable files, and bad
// input (one line, exit 2).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/cli_fixture.h"
#include "multiscope/record/ome_tiff_reader.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class RecordCli : public CliTest {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  void expect_input_error(const std::vector<std::string>& args, const std::string& names) const {
    std::string line;
    for (const auto& a : args) line += " " + a;
    const CliResult r = run(args);
    EXPECT_EQ(r.code, 2) << line << "\nstderr: " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << line << "\nstderr: " << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << line << "\nstderr should name '" << names << "': " << r.err;
    EXPECT_TRUE(r.out.empty()) << line << "\nstdout: " << r.out;
  }
};

TEST_F(RecordCli, RecordsTheSimulatorsCamerasWithTheStagePosition) {
  const CliResult r =
      run({"record", "--rig", "paper", "--out", path("rec"), "--frames", "10", "--sweep", "200", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  std::cout << "[ figures  ] record: " << j.dump() << "\n";
  EXPECT_EQ(j.at("frames"), 10);
  EXPECT_EQ(j.at("dropped"), 0);
  EXPECT_GT(j.at("frame_rate_hz").get<double>(), 0);
  EXPECT_GT(j.at("bytes_per_s").get<double>(), 0);
  ASSERT_EQ(j.at("cameras").size(), 3u);
  const rig::RigConfig paper = rig::rig_preset("paper");
  EXPECT_EQ(rig::load_rig(path("rec/rig.json")).name, "paper");
  std::vector<std::vector<record::OmePlane>> planes;
  for (size_t c = 0; c < 3; ++c) {
    const std::string name = paper.cameras[c].name;
    EXPECT_EQ(j.at("cameras")[c].at("frames"), 10);
    record::OmeTiffReader t(path("rec/" + name + ".ome.tif"));
    ASSERT_TRUE(t.has_ome_xml());
    EXPECT_EQ(t.pages(), 10u);
    EXPECT_EQ(t.metadata().name, name);
    EXPECT_NEAR(*t.metadata().physical_size_x_um, paper.cameras[c].geometry.um_per_px(), 1e-9);
    planes.push_back(t.metadata().planes);
  }
  // The stage swept: every plane has the position it was rendered at, the same in every camera.
  double moved = 0;
  for (size_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(planes[0][i].position_um);
    for (size_t c = 1; c < 3; ++c) EXPECT_EQ(planes[c][i].position_um, planes[0][i].position_um);
    moved = std::max(moved, std::abs(planes[0][i].position_um->x));
    EXPECT_EQ(planes[0][i].delta_t_s, double(i) / 30);
  }
  EXPECT_GT(moved, 10.0);
  // Recorded again from its replay: the same frames, times and positions.
  const CliResult again = run({"record", "--rig", "replay:" + path("rec"), "--out", path("again"), "--fps", "0"});
  ASSERT_EQ(again.code, 0) << again.err;
  for (const auto& c : paper.cameras) {
    record::OmeTiffReader a(path("rec/" + c.name + ".ome.tif")), b(path("again/" + c.name + ".ome.tif"));
    ASSERT_EQ(b.pages(), 10u);
    for (size_t i = 0; i < 10; ++i) {
      EXPECT_EQ(cv::norm(*a.next(), *b.next(), cv::NORM_INF), 0);
      EXPECT_EQ(a.metadata().planes[i].position_um, b.metadata().planes[i].position_um);
      EXPECT_EQ(a.metadata().planes[i].delta_t_s, b.metadata().planes[i].delta_t_s);
    }
  }
}

// `ulimit -f` (in blocks of 1024 bytes) as a full disk: exit 1, the reason
// on the last stderr line, every file readable with what was written.
TEST_F(RecordCli, AFileSizeLimitEndsTheRunWithReadableFiles) {
  const std::string cmd = "bash -c " +
                          shell_quote("ulimit -f 1500; exec " + shell_quote(MULTISCOPE_BIN) +
                                      " record --rig paper --fps 0 --frames 100 --out " + shell_quote(path("rec"))) +
                          " >" + shell_quote(path("out.txt")) + " 2>" + shell_quote(path("err.txt"));
  const int status = std::system(cmd.c_str());
  const std::string err = slurp(dir_ / "err.txt");
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1) << err;
  const std::string last = err.substr(err.rfind('\n', err.size() - 2) + 1);
  std::cout << "[ figures  ] " << last;
  EXPECT_EQ(last.rfind("multiscope: recording ", 0), 0u) << err;
  EXPECT_NE(last.find("size limit"), std::string::npos) << err;
  EXPECT_NE(last.find("closed and readable"), std::string::npos) << err;
  for (const char* cam : {"low", "mid", "high"}) {
    record::OmeTiffReader t(path(std::string("rec/") + cam + ".ome.tif"));
    ASSERT_TRUE(t.has_ome_xml()) << cam;
    EXPECT_GE(t.pages(), 3u) << cam;
    EXPECT_EQ(t.pages(), t.metadata().planes.size()) << cam;
    for (uint64_t i = 0; i < t.pages(); ++i) EXPECT_TRUE(t.next()) << cam << " page " << i;
  }
}

TEST_F(RecordCli, BadInputIsOneLineAndExitTwo) {
  ASSERT_EQ(run({"record", "--rig", "paper", "--out", path("rec"), "--frames", "1"}).code, 0);
  expect_input_error({"record", "--rig", "paper", "--out", path("rec"), "--frames", "1"}, "already holds a recording");
  expect_input_error({"record", "--rig", path("none.json"), "--out", path("r2")}, "none.json");
  expect_input_error({"record", "--rig", "replay:" + path("none"), "--out", path("r3")}, "none");
  expect_input_error({"record", "--rig", "paper"}, "--out");
  expect_input_error({"record", "--rig", "paper", "--out", path("r4"), "--seconds", "1", "--frames", "2"}, "--frames");
  expect_input_error({"record", "--rig", "paper", "--out", path("r5"), "--seconds", "-1"}, "--seconds");
}

}  // namespace
}  // namespace multiscope::testing
