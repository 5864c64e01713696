// The `multiscope` command line (README.md's contract), run as a process.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/cli_runner.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using Result = testing::CliResult;
using testing::count_lines;
using testing::slurp;

// A temporary directory per test, with the images the tests share.
class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("multiscope_cli_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const cv::Mat tex = image::random_texture({400, 400}, 5, 2.5);
    model_ = file("model.png");
    scene_ = file("scene.png");
    other_ = file("other.png");
    flat_ = file("flat.png");
    mask_small_ = file("mask_small.png");
    // The 64x64 patch around (200, 200) (centre 199.5) placed at (150.25, 120.5), turned 30 degrees.
    ASSERT_TRUE(cv::imwrite(model_, tex(cv::Rect(168, 168, 64, 64))));
    ASSERT_TRUE(cv::imwrite(scene_, image::place(tex, {320, 240}, 199.5, 199.5, 150.25, 120.5, 30.0)));
    ASSERT_TRUE(cv::imwrite(other_, image::random_texture({320, 240}, 6, 2.5)));
    ASSERT_TRUE(cv::imwrite(flat_, cv::Mat(40, 40, CV_8UC1, cv::Scalar(90))));
    ASSERT_TRUE(cv::imwrite(mask_small_, cv::Mat(30, 64, CV_8UC1, cv::Scalar(255))));
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  Result run(const std::vector<std::string>& args) const { return testing::run_cli(args, dir_); }

  // Exit 2, nothing on stdout, exactly one stderr line that contains `names`.
  void expect_input_error(const std::vector<std::string>& args, const std::string& names) const {
    std::string line;
    for (const auto& a : args) line += " " + a;
    const Result r = run(args);
    EXPECT_EQ(r.code, 2) << line << "\nstderr: " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << line << "\nstderr: " << r.err;
    EXPECT_TRUE(!r.err.empty() && r.err.back() == '\n') << line << "\nstderr: " << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << line << "\nstderr should name '" << names << "': " << r.err;
    EXPECT_TRUE(r.out.empty()) << line << "\nstdout: " << r.out;
  }

  // The one JSON object a --json run prints.
  static json parse_one_object(const Result& r) {
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(count_lines(r.out), 1) << r.out;
    json j = json::parse(r.out, nullptr, false);
    EXPECT_TRUE(j.is_object()) << r.out;
    return j;
  }

  fs::path dir_;
  std::string model_, scene_, other_, flat_, mask_small_;
};

// The JSON object has exactly matches, model_ms and search_ms; each match
// exactly x, y, angle, scale, score, r (scale 1 when scale is not searched).
TEST_F(Cli, MatchJsonHasTheDocumentedKeys) {
  const json j = parse_one_object(run({"match", "--model", model_, "--image", scene_, "--angles=-180:180", "--json"}));
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.size(), 3u) << j.dump();
  ASSERT_TRUE(j.contains("matches") && j["matches"].is_array()) << j.dump();
  ASSERT_TRUE(j.contains("model_ms") && j["model_ms"].is_number()) << j.dump();
  ASSERT_TRUE(j.contains("search_ms") && j["search_ms"].is_number()) << j.dump();
  EXPECT_GE(j["model_ms"].get<double>(), 0.0);
  EXPECT_GE(j["search_ms"].get<double>(), 0.0);
  ASSERT_EQ(j["matches"].size(), 1u) << j.dump();
  const json& m = j["matches"][0];
  EXPECT_EQ(m.size(), 6u) << m.dump();
  for (const char* k : {"x", "y", "angle", "scale", "score", "r"}) EXPECT_TRUE(m.contains(k) && m[k].is_number()) << k;
  EXPECT_EQ(m["scale"].get<double>(), 1.0);
  EXPECT_NEAR(m["x"].get<double>(), 150.25, 0.1);
  EXPECT_NEAR(m["y"].get<double>(), 120.5, 0.1);
  EXPECT_NEAR(m["angle"].get<double>(), 30.0, 0.1);
  const double r = m["r"].get<double>();
  EXPECT_NEAR(m["score"].get<double>(), r * r * 100.0, 1e-9);
  EXPECT_GT(m["score"].get<double>(), 90.0);
}

// --scales searches scale with the angles: a scene scaled by 1.06 gives
// scale 1.06 in the JSON.
TEST_F(Cli, ScalesAreSearchedAndReported) {
  const cv::Mat tex = image::random_texture({400, 400}, 5, 2.5);
  cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(199.5f, 199.5f), 30.0, 1.06);
  m.at<double>(0, 2) += 150.25 - 199.5;
  m.at<double>(1, 2) += 120.5 - 199.5;
  cv::Mat scaled;
  cv::warpAffine(tex, scaled, m, {320, 240}, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  const std::string scene = file("scaled.png");
  ASSERT_TRUE(cv::imwrite(scene, scaled));
  const json j = parse_one_object(
      run({"match", "--model", model_, "--image", scene, "--angles=-180:180", "--scales=0.9:1.1", "--json"}));
  ASSERT_EQ(j["matches"].size(), 1u) << j.dump();
  const json& r = j["matches"][0];
  EXPECT_NEAR(r["scale"].get<double>(), 1.06, 0.001 * 1.06) << r.dump();
  EXPECT_NEAR(r["x"].get<double>(), 150.25, 0.1);
  EXPECT_NEAR(r["y"].get<double>(), 120.5, 0.1);
  EXPECT_NEAR(r["angle"].get<double>(), 30.0, 0.1);
  // A saved model keeps its scale range, and a search outside it is refused.
  const std::string saved = file("scaled.msm");
  ASSERT_EQ(run({"match", "--model", model_, "--image", scene, "--angles=-180:180", "--scales=0.9:1.1", "--save-model",
                 saved})
                .code,
            0);
  const json k = parse_one_object(
      run({"match", "--model", saved, "--image", scene, "--angles=20:40", "--scales=1:1.1", "--json"}));
  ASSERT_EQ(k["matches"].size(), 1u) << k.dump();
  EXPECT_NEAR(k["matches"][0]["scale"].get<double>(), 1.06, 0.001 * 1.06) << k.dump();
  expect_input_error({"match", "--model", saved, "--image", scene, "--angles=20:40", "--scales=0.8:1"}, "scales");
}

// --angles=-180:180 and --angles -180:180 are the same request.
TEST_F(Cli, AnglesWithEqualsOrSpaceAreTheSame) {
  const json a = parse_one_object(run({"match", "--model", model_, "--image", scene_, "--angles=-180:180", "--json"}));
  const json b =
      parse_one_object(run({"match", "--model", model_, "--image", scene_, "--angles", "-180:180", "--json"}));
  ASSERT_TRUE(a.is_object() && b.is_object());
  EXPECT_EQ(a["matches"], b["matches"]);
  ASSERT_EQ(a["matches"].size(), 1u);
  // A narrower range that holds the angle finds the same pose.
  const json c = parse_one_object(run({"match", "--model", model_, "--image", scene_, "--angles", "20:40", "--json"}));
  ASSERT_EQ(c["matches"].size(), 1u);
  EXPECT_NEAR(c["matches"][0]["angle"].get<double>(), 30.0, 0.1);
}

// No instance above the minimum: exit 0 and an empty list.
TEST_F(Cli, NoMatchIsNotAnError) {
  const json j = parse_one_object(run({"match", "--model", model_, "--image", other_, "--min-score", "90", "--json"}));
  ASSERT_TRUE(j.is_object());
  ASSERT_TRUE(j.contains("matches") && j["matches"].is_array());
  EXPECT_TRUE(j["matches"].empty()) << j.dump();
  // The text form says so and exits 0 too.
  const Result t = run({"match", "--model", model_, "--image", other_, "--min-score", "90"});
  EXPECT_EQ(t.code, 0) << t.err;
  EXPECT_TRUE(t.err.empty()) << t.err;
}

// `example` writes a model and a scene with a known pose that `match` finds.
TEST_F(Cli, ExampleThenMatchFindsTheKnownPose) {
  const json e = parse_one_object(run({"example", "--out", file("ex"), "--json"}));
  ASSERT_TRUE(e.is_object());
  for (const char* k : {"model", "image", "x", "y", "angle"}) ASSERT_TRUE(e.contains(k)) << e.dump();
  const std::string model = e["model"], scene = e["image"];
  EXPECT_TRUE(fs::exists(model)) << model;
  EXPECT_TRUE(fs::exists(scene)) << scene;
  const json j = parse_one_object(run({"match", "--model", model, "--image", scene, "--angles=-180:180", "--json"}));
  ASSERT_EQ(j["matches"].size(), 1u) << j.dump();
  const json& m = j["matches"][0];
  EXPECT_NEAR(m["x"].get<double>(), e["x"].get<double>(), 0.1);
  EXPECT_NEAR(m["y"].get<double>(), e["y"].get<double>(), 0.1);
  EXPECT_NEAR(m["angle"].get<double>(), e["angle"].get<double>(), 0.1);
  EXPECT_GT(m["score"].get<double>(), 90.0);
  // Another pose, through the options.
  const json e2 = parse_one_object(
      run({"example", "--out", file("ex2"), "--x", "300.5", "--y", "250.25", "--angle", "-140", "--json"}));
  const json j2 = parse_one_object(run({"match", "--model", e2["model"].get<std::string>(), "--image",
                                        e2["image"].get<std::string>(), "--angles", "-180:180", "--json"}));
  ASSERT_EQ(j2["matches"].size(), 1u) << j2.dump();
  EXPECT_NEAR(j2["matches"][0]["x"].get<double>(), 300.5, 0.1);
  EXPECT_NEAR(j2["matches"][0]["y"].get<double>(), 250.25, 0.1);
  EXPECT_NEAR(j2["matches"][0]["angle"].get<double>(), -140.0, 0.1);
}

// A model saved with --save-model is accepted as --model and finds the same.
TEST_F(Cli, SavedModelFindsTheSameMatches) {
  const std::string saved = file("model.msm");
  const json a = parse_one_object(
      run({"match", "--model", model_, "--image", scene_, "--angles=-180:180", "--save-model", saved, "--json"}));
  ASSERT_TRUE(fs::exists(saved));
  const json b = parse_one_object(run({"match", "--model", saved, "--image", scene_, "--angles=-180:180", "--json"}));
  ASSERT_TRUE(a.is_object() && b.is_object());
  EXPECT_EQ(a["matches"], b["matches"]);
}

TEST_F(Cli, MissingFilesAreInputErrors) {
  expect_input_error({"match", "--model", file("nope.png"), "--image", scene_}, file("nope.png"));
  expect_input_error({"match", "--model", model_, "--image", file("nope.png")}, file("nope.png"));
  expect_input_error({"match", "--model", model_, "--image", scene_, "--mask", file("nope.png")}, file("nope.png"));
}

TEST_F(Cli, CorruptFilesAreInputErrors) {
  const std::string bad_png = file("bad.png");
  std::ofstream(bad_png) << "\x89PNG\r\n\x1a\n this is not a png";
  expect_input_error({"match", "--model", bad_png, "--image", scene_}, bad_png);
  expect_input_error({"match", "--model", model_, "--image", bad_png}, bad_png);
  // A model file cut in half.
  const std::string saved = file("model.msm"), cut = file("cut.msm");
  ASSERT_EQ(run({"match", "--model", model_, "--image", scene_, "--save-model", saved}).code, 0);
  const std::string bytes = slurp(saved);
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expect_input_error({"match", "--model", cut, "--image", scene_}, cut);
  // A model file of another version.
  std::string v2 = bytes;
  const size_t at = v2.find("\"version\": 1");
  ASSERT_NE(at, std::string::npos);
  v2.replace(at, 12, "\"version\": 7");
  const std::string other_version = file("v7.msm");
  std::ofstream(other_version, std::ios::binary) << v2;
  expect_input_error({"match", "--model", other_version, "--image", scene_}, "version");
}

TEST_F(Cli, BadModelsAreInputErrors) {
  expect_input_error({"match", "--model", scene_, "--image", model_}, "larger");
  expect_input_error({"match", "--model", flat_, "--image", scene_}, "flat");
  expect_input_error({"match", "--model", model_, "--image", scene_, "--mask", mask_small_}, "mask");
  // A saved model made for angle 0 cannot search a range.
  const std::string saved = file("zero.msm");
  ASSERT_EQ(run({"match", "--model", model_, "--image", scene_, "--save-model", saved}).code, 0);
  expect_input_error({"match", "--model", saved, "--image", scene_, "--angles", "-10:10"}, "angles");
}

TEST_F(Cli, BadOptionValuesAreInputErrors) {
  const std::vector<std::string> base{"match", "--model", model_, "--image", scene_};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  expect_input_error(with({"--min-score", "120"}), "score");
  expect_input_error(with({"--min-score=-1"}), "score");
  expect_input_error(with({"--min-score", "abc"}), "min-score");
  expect_input_error(with({"--max-results", "0"}), "results");
  expect_input_error(with({"--max-overlap", "1.5"}), "overlap");
  expect_input_error(with({"--region", "1,2,3"}), "region");
  expect_input_error(with({"--region", "1,2,0,5"}), "region");
  expect_input_error(with({"--region", "5000,5000,10,10"}), "region");
  // Inside the image, but no centre there keeps the 64x64 model in it: the
  // message names the region and the model's size.
  expect_input_error(with({"--region", "0,0,10,10"}), "region 0,0,10,10");
  expect_input_error(with({"--region", "300,0,20,240"}), "64x64 model");
  expect_input_error(with({"--scales", "1.1:0.9"}), "scales");
  expect_input_error(with({"--scales", "0.2:1"}), "scales");
  expect_input_error(with({"--scales", "abc"}), "scales");
  expect_input_error(with({"--angles", "10:5"}), "angles");
  expect_input_error(with({"--angles", "abc"}), "angles");
  expect_input_error(with({"--angles", "0:400"}), "angles");
  expect_input_error(with({"--top-level", "99"}), "top level");
  expect_input_error(with({"--repeat", "0"}), "repeat");
}

TEST_F(Cli, BadCommandLinesExitTwo) {
  expect_input_error({"match", "--model", model_}, "--image");
  expect_input_error({"match", "--model", model_, "--image", scene_, "--frobnicate"}, "--frobnicate");
  const Result r = run({});
  EXPECT_EQ(r.code, 2) << r.err;
}

}  // namespace
}  // namespace multiscope::cli
