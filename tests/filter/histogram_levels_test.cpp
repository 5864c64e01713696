#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/filter/histogram.h"
#include "multiscope/filter/levels.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::filter {
namespace {

cv::Mat ramp() {  // every grey level once
  cv::Mat m(1, 256, CV_8U);
  for (int v = 0; v < 256; ++v) m.at<uchar>(v) = uchar(v);
  return m;
}

TEST(Histogram, BinsAndStatistics) {
  cv::Mat m(2, 5, CV_8U);
  const uchar v[] = {0, 10, 10, 20, 30, 40, 50, 60, 200, 255};
  for (int i = 0; i < 10; ++i) m.at<uchar>(i / 5, i % 5) = v[i];
  const Histogram h = compute_histogram(m);
  EXPECT_EQ(h.bins[10], 2u);
  EXPECT_EQ(h.bins[255], 1u);
  EXPECT_EQ(h.stats.pixels, 10u);
  EXPECT_DOUBLE_EQ(h.stats.mean, 67.5);
  double var = 0;
  for (uchar x : v) var += (x - 67.5) * (x - 67.5);
  EXPECT_NEAR(h.stats.std, std::sqrt(var / 10), 1e-9);
  EXPECT_EQ(h.stats.min, 0);
  EXPECT_EQ(h.stats.max, 255);
  EXPECT_EQ(h.stats.p50, 30);  // the lower median of 10 values
  EXPECT_EQ(h.stats.p1, 0);
  EXPECT_EQ(h.stats.p99, 255);
}

TEST(Histogram, PercentilesOfTheRamp) {
  const Histogram h = compute_histogram(ramp());
  EXPECT_EQ(percentile_level(h.bins, 0), 0);
  EXPECT_EQ(percentile_level(h.bins, 50), 127);  // 128 of 256 values <= 127
  EXPECT_EQ(percentile_level(h.bins, 100), 255);
  EXPECT_EQ(h.stats.p1, 2);  // ceil(2.56) = 3 values: 0, 1, 2
  EXPECT_EQ(h.stats.p99, 253);
  EXPECT_THROW(compute_histogram(cv::Mat()), InputError);
  EXPECT_THROW(compute_histogram(cv::Mat(3, 3, CV_16U)), InputError);
}

// The paper's black/white references (§3.1): black 30 for all cameras, white
// 0 (none, i.e. 255), 150 and 110. Every grey level, by the definition
// out = round(255 (v - black) / (white - black)), halves up, clamped.
TEST(Levels, PaperSettingsReproduceExactly) {
  const struct {
    const char* text;
    double black, white;
  } cams[] = {{"levels:black=30,white=0", 30, 255},
              {"levels:black=30,white=150", 30, 150},
              {"levels:black=30,white=110", 30, 110}};
  for (const auto& c : cams) {
    SCOPED_TRACE(c.text);
    Pipeline p = Pipeline::parse(c.text);
    const cv::Mat out = p.apply(ramp());
    for (int v = 0; v < 256; ++v) {
      const double exact = 255.0 * (v - c.black) / (c.white - c.black);
      const int want = int(std::clamp(std::floor(exact + 0.5), 0.0, 255.0));
      ASSERT_EQ(out.at<uchar>(v), want) << "grey level " << v;
    }
    // The ends and the middle, spelled out.
    EXPECT_EQ(out.at<uchar>(30), 0);
    EXPECT_EQ(out.at<uchar>(0), 0);
    EXPECT_EQ(out.at<uchar>(int(c.white)), 255);
  }
  const cv::Mat t = levels_table({30, 150});
  EXPECT_EQ(t.at<uchar>(90), 128);  // 127.5 rounds up
  EXPECT_EQ(t.at<uchar>(150), 255);
  EXPECT_EQ(t.at<uchar>(149), 253);  // 252.875
  EXPECT_EQ(levels_table({30, 110}).at<uchar>(70), 128);
}

TEST(Levels, GainIsTheSameMapping) {
  // out = 2 v - 60 is black 30, white 157.5.
  const Levels l = levels_from_gain(2.0, -60.0);
  EXPECT_DOUBLE_EQ(l.black, 30.0);
  EXPECT_DOUBLE_EQ(l.white, 157.5);
  Pipeline p = Pipeline::parse("levels:gain=2,offset=-60");
  const cv::Mat out = p.apply(ramp());
  for (int v = 0; v < 256; ++v) ASSERT_EQ(out.at<uchar>(v), std::clamp(2 * v - 60, 0, 255)) << v;
  EXPECT_THROW(apply_levels(ramp(), {100, 100}), InputError);
  EXPECT_THROW(levels_from_gain(0, 0), InputError);
}

// Three views of one scene at the rig's zooms and very different brightness
// and contrast: levels:auto brings their 1st and 99th percentiles together.
TEST(Levels, AutoAlignsThreeViewsOfDifferentBrightness) {
  const cv::Mat scene = image::random_texture({1280, 960}, 11, 3.0, 0, 255);
  const struct { double zoom, gain, offset; } views[] = {{1.0, 0.9, 40}, {1.5, 0.55, 20}, {3.0, 0.3, 8}};
  std::vector<HistogramStats> before, after;
  for (const auto& v : views) {
    const int w = int(std::lround(640 / v.zoom)), h = int(std::lround(480 / v.zoom));
    cv::Mat view, dim;
    cv::resize(scene(cv::Rect((1280 - w) / 2, (960 - h) / 2, w, h)), view, {640, 480}, 0, 0, cv::INTER_LINEAR);
    view.convertTo(dim, CV_8U, v.gain, v.offset);
    before.push_back(compute_histogram(dim).stats);
    Pipeline p = Pipeline::parse("levels:auto");
    after.push_back(compute_histogram(p.apply(dim)).stats);
  }
  auto spread = [](const std::vector<HistogramStats>& s, int HistogramStats::*m) {
    int lo = 255, hi = 0;
    for (const auto& x : s) lo = std::min(lo, x.*m), hi = std::max(hi, x.*m);
    return hi - lo;
  };
  std::cout << "[ figures  ] levels:auto p1 spread " << spread(before, &HistogramStats::p1) << " -> "
            << spread(after, &HistogramStats::p1) << ", p99 spread " << spread(before, &HistogramStats::p99) << " -> "
            << spread(after, &HistogramStats::p99) << " grey levels\n";
  EXPECT_GT(spread(before, &HistogramStats::p99), 50);  // the views really differ
  EXPECT_LE(spread(after, &HistogramStats::p1), 5);
  EXPECT_LE(spread(after, &HistogramStats::p99), 5);
}

TEST(Levels, AutoOnAFlatImageIsTheIdentity) {
  const cv::Mat flat(20, 20, CV_8U, cv::Scalar(77));
  Pipeline p = Pipeline::parse("levels");
  EXPECT_EQ(cv::countNonZero(p.apply(flat) != flat), 0);
}

TEST(Levels, EqualizeIsOpenCVs) {
  const cv::Mat tex = image::random_texture({200, 100}, 3, 2.0, 60, 140);
  cv::Mat want;
  cv::equalizeHist(tex, want);
  Pipeline p = Pipeline::parse("equalize");
  EXPECT_EQ(cv::countNonZero(p.apply(tex) != want), 0);
}

}  // namespace
}  // namespace multiscope::filter
