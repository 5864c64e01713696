// The filter, histogram and spectrum commands, run as processes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "common/cli_runner.h"
#include "multiscope/image/synthetic.h"
#include "test_util.h"

namespace multiscope::filter {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using Result = ::multiscope::testing::CliResult;
using ::multiscope::testing::count_lines;
using ::multiscope::testing::slurp;

class FilterCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("multiscope_filter_cli_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const cv::Mat clean = image::random_texture({320, 240}, 3, 2.0, 50, 205);
    noisy_ = file("noisy.png");
    ASSERT_TRUE(cv::imwrite(noisy_, testing::add_gratings(clean, {{20, 6.4, 30, 0.5}, {20, 9.9, 115, 0.1}})));
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  Result run(const std::vector<std::string>& args) const { return ::multiscope::testing::run_cli(args, dir_); }
  json one_object(const Result& r) const {
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(count_lines(r.out), 1) << r.out;
    json j = json::parse(r.out, nullptr, false);
    EXPECT_TRUE(j.is_object()) << r.out;
    return j;
  }
  void expect_input_error(const std::vector<std::string>& args, const std::string& names) const {
    const Result r = run(args);
    std::string line;
    for (const auto& a : args) line += " " + a;
    EXPECT_EQ(r.code, 2) << line << "\n" << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << line << "\n" << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << line << "\nstderr should name '" << names << "': " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }

  fs::path dir_;
  std::string noisy_;
};

TEST_F(FilterCli, FilterJsonHasStepTimesAndStatistics) {
  const std::string out = file("out.png");
  const json j =
      one_object(run({"filter", "--pipeline", "levels:black=40,white=240|notch:auto|open:3", noisy_, out, "--json"}));
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(fs::exists(out));
  ASSERT_TRUE(j["steps"].is_array());
  ASSERT_EQ(j["steps"].size(), 3u);
  EXPECT_EQ(j["steps"][1]["step"], "notch:auto");
  for (const auto& s : j["steps"]) EXPECT_GE(s["ms"].get<double>(), 0.0);
  EXPECT_EQ(j["steps"][1]["peaks"].size(), 2u);
  for (const char* when : {"before", "after"})
    for (const char* k : {"mean", "std", "min", "max", "p1", "p50", "p99"})
      EXPECT_TRUE(j[when][k].is_number()) << when << k;
  // The gratings' dark troughs went below black 40, the texture under them did not.
  EXPECT_LT(j["before"]["min"].get<int>(), 40);
  EXPECT_GT(j["after"]["min"].get<int>(), 0);
  EXPECT_TRUE(j["total_ms"].is_number());
  // The default pipeline, and the text form.
  EXPECT_EQ(one_object(run({"filter", noisy_, out, "--json"}))["pipeline"], "levels:auto|notch:auto|open:3");
  const Result t = run({"filter", "--pipeline", "open:3", noisy_, out});
  EXPECT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("open:3"), std::string::npos);
}

TEST_F(FilterCli, HistogramJsonAndPlot) {
  const std::string plot = file("hist.png");
  const json j = one_object(run({"histogram", noisy_, "--json", "--plot", plot}));
  ASSERT_TRUE(j["bins"].is_array());
  ASSERT_EQ(j["bins"].size(), 256u);
  uint64_t total = 0;
  for (const auto& b : j["bins"]) total += b.get<uint64_t>();
  EXPECT_EQ(total, 320u * 240u);
  EXPECT_EQ(j["stats"]["pixels"], 320 * 240);
  const cv::Mat png = cv::imread(plot);
  ASSERT_FALSE(png.empty()) << "no PNG plot at " << plot;
  EXPECT_EQ(png.cols, 800);
  EXPECT_EQ(png.rows, 360);
}

TEST_F(FilterCli, SpectrumListsThePeaks) {
  const std::string out = file("spec.png");
  const json j = one_object(run({"spectrum", noisy_, "--out", out, "--json", "--mark"}));
  ASSERT_TRUE(j["peaks"].is_array());
  ASSERT_EQ(j["peaks"].size(), 2u);
  for (const auto& p : j["peaks"])
    for (const char* k : {"u", "v", "period_px", "angle_deg", "freq_cyc_per_px", "strength_db"})
      EXPECT_TRUE(p[k].is_number()) << k;
  const cv::Mat s = cv::imread(out, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s.size(), cv::Size(320, 240));
  // The listed peaks, fed back as notch:at, filter the same.
  std::string at;
  for (const auto& p : j["peaks"]) {
    if (!at.empty()) at.push_back(';');
    at.append(std::to_string(p["u"].get<double>())).append(",").append(std::to_string(p["v"].get<double>()));
  }
  const json f = one_object(run({"filter", "--pipeline", "notch:at=" + at, noisy_, file("at.png"), "--json"}));
  EXPECT_EQ(f["steps"][0]["peaks"].size(), 2u);
}

TEST_F(FilterCli, BadInputIsOneLineAndExitTwo) {
  const std::string out = file("out.png");
  expect_input_error({"filter", "--pipeline", "open:3", file("nope.png"), out}, "nope.png");
  const std::string bad = file("bad.png");
  std::ofstream(bad) << "\x89PNG\r\n\x1a\n not a png";
  expect_input_error({"filter", "--pipeline", "open:3", bad, out}, "bad.png");
  expect_input_error({"filter", "--pipeline", "levels|blur:3", noisy_, out}, "unknown step 'blur'");
  expect_input_error({"filter", "--pipeline", "open:size=4", noisy_, out}, "size");
  expect_input_error({"filter", "--pipeline", "open:3", noisy_, file("no/such/dir/out.png")}, "cannot write");
  expect_input_error({"histogram", file("nope.png")}, "nope.png");
  expect_input_error({"histogram", noisy_, "--plot", file("no/such/dir/h.png")}, "--plot");
  expect_input_error({"spectrum", noisy_}, "--out");
  expect_input_error({"spectrum", noisy_, "--out", file("s.png"), "--notch", "threshold=abc"}, "threshold");
  expect_input_error({"spectrum", bad, "--out", file("s.png")}, "bad.png");
}

}  // namespace
}  // namespace multiscope::filter
