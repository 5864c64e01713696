// multiscope camera list|info|grab through the binary: against Aravis's fake
// GigE Vision camera run as a process, and on image files; exit codes 2 for
// bad input and 1 for a device that fails, with one stderr line.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "camera/fake_gige_camera.h"
#include "camera/fake_pattern.h"
#include "common/cli_fixture.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::testing {
namespace {

namespace fs = std::filesystem;

class CameraCli : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    fake_.start();
  }
  void TearDown() override {
    fake_.kill();
    CliTest::TearDown();
  }
  nlohmann::json json_of(const std::vector<std::string>& args) const {
    const CliResult r = run(args);
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  }
  FakeGigeCamera fake_;
};

TEST_F(CameraCli, ListShowsTheFakeGigeCameraWithTheSourceThatOpensIt) {
  const nlohmann::json j = json_of({"camera", "list", "--json"});
  ASSERT_TRUE(j.is_array());
  bool found = false;
  for (const auto& d : j)
    if (d["source"] == "aravis:Aravis-Fake-GV01") {
      found = true;
      EXPECT_EQ(d["kind"], "aravis");
      EXPECT_EQ(d["vendor"], "Aravis");
      EXPECT_EQ(d["model"], "Fake");
      EXPECT_EQ(d["serial"], "GV01");
      EXPECT_EQ(d["address"], "127.0.0.1");
      EXPECT_EQ(d["protocol"], "GigEVision");
    }
  EXPECT_TRUE(found) << j.dump();
  const CliResult text = run({"camera", "list"});
  EXPECT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("aravis:Aravis-Fake-GV01"), std::string::npos) << text.out;
}

TEST_F(CameraCli, InfoGivesSizeFormatRateAndTheExposureAndGainRanges) {
  const nlohmann::json j =
      json_of({"camera", "info", "--source", "aravis:Aravis-Fake-GV01?width=640&height=480&fps=20", "--json"});
  EXPECT_EQ(j["kind"], "aravis");
  EXPECT_EQ(j["model"], "Aravis Fake");
  EXPECT_EQ(j["size_px"], nlohmann::json({640, 480}));
  EXPECT_EQ(j["pixel_format"], "Mono8");
  EXPECT_NEAR(j["frame_rate_hz"].get<double>(), 20.0, 0.01);
  EXPECT_EQ(j["exposure_us_range"], nlohmann::json({10.0, 10000000.0}));
  EXPECT_EQ(j["gain_range"], nlohmann::json({0.0, 10.0}));
  EXPECT_TRUE(j["exposure_us"].is_number());
}

TEST_F(CameraCli, GrabWritesTheFramesAndReportsThem) {
  const fs::path out = dir_ / "grabbed";
  const nlohmann::json j =
      json_of({"camera", "grab", "--source", "aravis:Aravis-Fake-GV01?width=640&height=480&exposure_us=10000&gain=0",
               "--frames", "5", "--out", out.string(), "--json"});
  EXPECT_EQ(j["source"], "aravis:Aravis-Fake-GV01?width=640&height=480&exposure_us=10000&gain=0");
  EXPECT_EQ(j["frames"], 5);
  EXPECT_EQ(j["size_px"], nlohmann::json({640, 480}));
  EXPECT_GT(j["fps"].get<double>(), 0);
  EXPECT_TRUE(j["dropped"].is_number_unsigned());
  for (int n = 0; n < 5; ++n) {
    const cv::Mat f = cv::imread((out / cv::format("frame_%04d.png", n)).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(f.size(), cv::Size(640, 480)) << n;
    EXPECT_EQ(f.type(), CV_8UC1);
    EXPECT_GT(fake_frame_id(f), 0) << "frame " << n << " is not the fake's";
  }
  EXPECT_FALSE(fs::exists(out / "frame_0005.png"));
}

TEST_F(CameraCli, BadInputIsExitTwoNamingIt) {
  expect_input_error({"camera", "info", "--source", "aravis:Aravis-Fake-GV01?colour=red"}, "unknown option 'colour'");
  expect_input_error({"camera", "info", "--source", "aravis:Aravis-Fake-GV01?NoSuchFeature=1"},
                     "aravis:Aravis-Fake-GV01 (Aravis Fake): the camera has no feature 'NoSuchFeature'");
  expect_input_error({"camera", "info", "--source", "aravis:No-Such-Camera"}, "aravis:No-Such-Camera: no camera");
  expect_input_error({"camera", "info", "--source", "aravis:Aravis-Fake-GV01?gain=99"}, "GainRaw 99 is outside");
  expect_input_error({"camera", "grab", "--source", "aravis:Aravis-Fake-GV01", "--frames", "0", "--out", "x"},
                     "--frames 0");
  expect_input_error({"camera", "info", "--source", "usb:0"}, "unknown source");
  expect_input_error({"camera", "info", "--source", "device:63"}, "no such device");
}

TEST_F(CameraCli, ADeviceThatFailsIsExitOne) {
  const CliResult r = run({"camera", "grab", "--source", "aravis:Aravis-Fake-GV01?trigger=line0&timeout_s=0.5",
                           "--frames", "1", "--out", (dir_ / "none").string()});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("no frame within 0.5 s although the camera answers: no trigger on Line0"), std::string::npos)
      << r.err;
}

TEST_F(CameraCli, FilesWorkAsEveryOtherSource) {
  for (int n = 0; n < 3; ++n)
    cv::imwrite((dir_ / cv::format("in_%02d.png", n)).string(), image::random_texture({48, 32}, uint64_t(n + 1)));
  const std::string source = "file:" + (dir_ / "in_%02d.png").string();
  const nlohmann::json info = json_of({"camera", "info", "--source", source, "--json"});
  EXPECT_EQ(info["kind"], "file");
  EXPECT_EQ(info["size_px"], nlohmann::json({48, 32}));
  const nlohmann::json grab =
      json_of({"camera", "grab", "--source", source, "--frames", "3", "--out", (dir_ / "out").string(), "--json"});
  EXPECT_EQ(grab["frames"], 3);
  EXPECT_NEAR(grab["fps"].get<double>(), 30.0, 1e-9);  // a file sequence's nominal rate
  for (int n = 0; n < 3; ++n)
    EXPECT_EQ(cv::norm(cv::imread((dir_ / "out" / cv::format("frame_%04d.png", n)).string(), cv::IMREAD_UNCHANGED),
                       image::random_texture({48, 32}, uint64_t(n + 1)), cv::NORM_INF),
              0);
  std::ofstream(dir_ / "a_file") << "x";
  expect_input_error({"camera", "grab", "--source", source, "--out", (dir_ / "a_file").string()}, "not a directory");
}

}  // namespace
}  // namespace multiscope::testing
