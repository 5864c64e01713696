#include "multiscope/filter/morphology.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/filter/rank.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::filter {
namespace {

int differing(const cv::Mat& a, const cv::Mat& b) { return cv::countNonZero(a != b); }

// Opening (erosion then dilation, eq. 3.2) removes single-pixel bright spikes
// and leaves larger bright parts; closing does the same for dark ones.
TEST(Morphology, OpeningRemovesSinglePixelSpikes) {
  cv::Mat img(60, 80, CV_8U, cv::Scalar(40));
  cv::rectangle(img, cv::Rect(20, 20, 15, 10), cv::Scalar(200), cv::FILLED);
  cv::Mat spiky = img.clone();
  cv::RNG rng(3);
  for (int i = 0; i < 60; ++i) spiky.at<uchar>(rng.uniform(0, 60), rng.uniform(0, 80)) = 255;
  Pipeline p = Pipeline::parse("open:3");
  const cv::Mat opened = p.apply(spiky);
  // Spikes inside the rectangle stay 255 -> 200 after opening; everywhere the result is the clean image.
  EXPECT_EQ(differing(opened, img), 0);
  cv::Mat pits = img.clone();
  for (int i = 0; i < 60; ++i) pits.at<uchar>(rng.uniform(0, 60), rng.uniform(0, 80)) = 0;
  Pipeline c = Pipeline::parse("close:3");
  EXPECT_EQ(differing(c.apply(pits), img), 0);
}

TEST(Morphology, StepsAreOpenCVs) {
  const cv::Mat tex = image::random_texture({120, 90}, 4, 1.5);
  const struct {
    const char* text;
    int op, shape;
    cv::Size size;
  } cases[] = {{"erode", cv::MORPH_ERODE, cv::MORPH_RECT, {3, 3}},
               {"dilate:5x3", cv::MORPH_DILATE, cv::MORPH_RECT, {5, 3}},
               {"open:size=5,shape=ellipse", cv::MORPH_OPEN, cv::MORPH_ELLIPSE, {5, 5}},
               {"close:7,shape=cross", cv::MORPH_CLOSE, cv::MORPH_CROSS, {7, 7}}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    cv::Mat want;
    cv::morphologyEx(tex, want, c.op, cv::getStructuringElement(c.shape, c.size));
    Pipeline p = Pipeline::parse(c.text);
    EXPECT_EQ(differing(p.apply(tex), want), 0);
  }
  EXPECT_THROW(open(tex, {{4, 4}, ElementShape::rect}), InputError);
}

// Brute force: sort each replicated-border window.
cv::Mat rank_brute(const cv::Mat& img, int size, double p) {
  const int r = size / 2, n = size * size, want = int(std::lround(p / 100.0 * (n - 1)));
  cv::Mat out(img.size(), CV_8U);
  std::vector<uchar> w;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      w.clear();
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx)
          w.push_back(img.at<uchar>(std::clamp(y + dy, 0, img.rows - 1), std::clamp(x + dx, 0, img.cols - 1)));
      std::nth_element(w.begin(), w.begin() + want, w.end());
      out.at<uchar>(y, x) = w[want];
    }
  return out;
}

TEST(Rank, EveryPercentileMatchesBruteForce) {
  const cv::Mat tex = image::random_texture({47, 33}, 8, 0.7);
  for (int size : {1, 3, 5, 7})
    for (double p : {0.0, 10.0, 25.0, 50.0, 62.5, 90.0, 100.0}) {
      SCOPED_TRACE(::testing::Message() << "size " << size << " p " << p);
      EXPECT_EQ(differing(rank_filter(tex, size, p), rank_brute(tex, size, p)), 0);
    }
  Pipeline med = Pipeline::parse("rank:median,size=5");
  cv::Mat want;
  cv::medianBlur(tex, want, 5);
  EXPECT_EQ(differing(med.apply(tex), want), 0);
  Pipeline mn = Pipeline::parse("rank:min"), mx = Pipeline::parse("rank:max"), p25 = Pipeline::parse("rank:p=25");
  EXPECT_EQ(differing(mn.apply(tex), rank_brute(tex, 3, 0)), 0);
  EXPECT_EQ(differing(mx.apply(tex), rank_brute(tex, 3, 100)), 0);
  EXPECT_EQ(differing(p25.apply(tex), rank_brute(tex, 3, 25)), 0);
  EXPECT_THROW(rank_filter(tex, 4, 50), InputError);
  EXPECT_THROW(rank_filter(tex, 3, 101), InputError);
}

TEST(Morphology, ThinningGivesAOnePixelSkeleton) {
  cv::Mat img(60, 100, CV_8U, cv::Scalar(0));
  cv::rectangle(img, cv::Rect(10, 20, 80, 9), cv::Scalar(255), cv::FILLED);  // a bar 9 px thick
  Pipeline p = Pipeline::parse("thin");
  const cv::Mat sk = p.apply(img);
  // Inside the bar and far from its ends, every column holds exactly one skeleton pixel on the bar's axis.
  for (int x = 25; x < 75; ++x) {
    int count = 0, row = -1;
    for (int y = 0; y < 60; ++y)
      if (sk.at<uchar>(y, x)) ++count, row = y;
    EXPECT_EQ(count, 1) << "column " << x;
    EXPECT_NEAR(row, 24, 1) << "column " << x;
  }
  EXPECT_EQ(cv::countNonZero(sk & ~img), 0);  // within the shape
  Pipeline g = Pipeline::parse("thin:guo");
  EXPECT_GT(cv::countNonZero(g.apply(img)), 40);
}

TEST(Morphology, ThickeningGrowsWithoutMerging) {
  cv::Mat img(40, 60, CV_8U, cv::Scalar(0));
  cv::rectangle(img, cv::Rect(10, 10, 10, 10), cv::Scalar(255), cv::FILLED);
  cv::rectangle(img, cv::Rect(24, 10, 10, 10), cv::Scalar(255), cv::FILLED);  // a 4-px gap
  Pipeline p = Pipeline::parse("thicken:3");
  const cv::Mat t = p.apply(img);
  EXPECT_EQ(cv::countNonZero(img & ~t), 0);  // nothing lost
  EXPECT_GT(cv::countNonZero(t), cv::countNonZero(img) + 40);
  cv::Mat labels;
  EXPECT_EQ(cv::connectedComponents(t, labels, 4), 3);  // background + the two squares, still apart
  Pipeline zero = Pipeline::parse("thicken:passes=0");
  EXPECT_EQ(differing(zero.apply(img), img), 0);
}

}  // namespace
}  // namespace multiscope::filter
