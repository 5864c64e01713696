// multiscope focus through the binary: the JSON a stack gives (its sharpest
// frame, the peak interpolated between frames), an ROI, and bad input as one
// line and exit 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/cli_runner.h"
#include "multiscope/image/synthetic.h"

namespace multiscope {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class FocusCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "multiscope_focus_cli_";
    name.append(info->name()).append("_").append(std::to_string(getpid()));
    dir_ = fs::temp_directory_path() / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A stack whose blur is least between frames 2 and 3, nearer 2: sigma = |i - 2.3| + 0.4.
    const cv::Mat tex = image::random_texture({160, 120}, 8, 1.0, 30, 220);
    for (int i = 0; i < 6; ++i) {
      cv::Mat b;
      cv::GaussianBlur(tex, b, {}, std::abs(i - 2.3) + 0.4);
      const char file_name[] = {'f', char('0' + i), '.', 'p', 'n', 'g', '\0'};
      stack_.push_back(path(file_name));
      ASSERT_TRUE(cv::imwrite(stack_.back(), b));
    }
    ASSERT_TRUE(cv::imwrite(path("small.png"), cv::Mat(60, 80, CV_8U, cv::Scalar(100))));
    std::ofstream(path("broken.png")) << "not a png";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  ::multiscope::testing::CliResult run(std::vector<std::string> args) const {
    args.insert(args.begin(), "focus");
    return ::multiscope::testing::run_cli(args, dir_);
  }
  void expect_input_error(const std::vector<std::string>& args, const std::string& says) const {
    const auto r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(::multiscope::testing::count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
  }
  fs::path dir_;
  std::vector<std::string> stack_;
};

TEST_F(FocusCli, JsonNamesTheSharpestFrameAndThePeakBetweenFrames) {
  for (const char* measure : {"auto", "tenengrad", "brenner", "normalized_variance", "variance_of_laplacian"}) {
    std::vector<std::string> args = stack_;
    args.insert(args.end(), {"--measure", measure, "--json"});
    const auto r = run(args);
    ASSERT_EQ(r.code, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["measure"], std::string(measure) == "auto" ? "normalized_tenengrad" : measure);
    ASSERT_EQ(j["frames"].size(), 6u);
    for (size_t i = 0; i < 6; ++i) {
      EXPECT_EQ(j["frames"][i]["file"], stack_[i]);
      EXPECT_GT(j["frames"][i]["sharpness"].get<double>(), 0);
    }
    EXPECT_EQ(j["best"]["index"], 2) << measure;
    EXPECT_EQ(j["best"]["file"], stack_[2]);
    const double p = j["best"]["position"];
    EXPECT_GT(p, 2.0) << measure;  // between frames 2 and 3, nearer 2
    EXPECT_LT(p, 2.5) << measure;
  }
}

TEST_F(FocusCli, AnRoiAndTheTextTable) {
  std::vector<std::string> args = stack_;
  args.insert(args.end(), {"--roi", "10,10,100,80"});
  const auto r = run(args);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("sharpest: frame 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("<- best"), std::string::npos) << r.out;
  const auto one = run({stack_[0], "--json"});
  ASSERT_EQ(one.code, 0) << one.err;
  EXPECT_EQ(json::parse(one.out)["best"]["position"], 0.0);
}

TEST_F(FocusCli, BadInputIsOneLineAndExit2) {
  expect_input_error({}, "no image");
  expect_input_error({path("missing.png")}, "missing.png");
  expect_input_error({stack_[0], path("broken.png")}, "broken.png");
  expect_input_error({stack_[0], path("small.png")}, "one size");
  expect_input_error({stack_[0], "--roi", "100,100,100,100"}, "not inside");
  expect_input_error({stack_[0], "--roi", "1,2,3"}, "X,Y,W,H");
  expect_input_error({stack_[0], "--roi", "0,0,0,10"}, "positive");
  expect_input_error({stack_[0], "--measure", "sharpest"}, "unknown measure");
}

}  // namespace
}  // namespace multiscope
