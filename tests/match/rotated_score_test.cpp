#include "multiscope/match/rotated_score.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/match/template_variant.h"

namespace multiscope::match {
namespace {

cv::Mat smooth_noise(cv::Size size, uint64_t seed) {
  cv::Mat n(size, CV_32F);
  cv::RNG rng(seed);
  rng.fill(n, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(n, n, {0, 0}, 2.0);
  cv::normalize(n, n, 20, 235, cv::NORM_MINMAX);
  return n;
}

struct ModelCase {
  const char* name;
  cv::Mat values, mask;
};

std::vector<ModelCase> models() {
  const cv::Mat v = smooth_noise({81, 52}, 3);
  cv::Mat v8;
  v.convertTo(v8, CV_8U);
  cv::Mat grey;
  v8.convertTo(grey, CV_32F);  // integral grey levels, as a taught model
  cv::Mat full(grey.size(), CV_8U, cv::Scalar(255));
  cv::Mat ellipse = cv::Mat::zeros(grey.size(), CV_8U);
  cv::ellipse(ellipse, {40, 26}, {38, 22}, 15, 0, 360, cv::Scalar(255), cv::FILLED);
  cv::Mat holed = full.clone();
  cv::rectangle(holed, cv::Rect(20, 10, 30, 12), cv::Scalar(0), cv::FILLED);  // a jaw gap
  return {{"no mask", grey, full}, {"ellipse", grey, ellipse}, {"hole", grey, holed}};
}

// The one-pass score agrees with rotating the model and scoring it, for
// masked and unmasked models, any angle and fractional placements; only
// the interpolation's rounding differs (OpenCV's warp rounds positions to
// 1/32 px).
TEST(RotatedScorer, AgreesWithRotateModelThenExactNcc) {
  cv::Mat img8;
  smooth_noise({320, 240}, 11).convertTo(img8, CV_8U);
  for (const ModelCase& mc : models()) {
    const double cx = (mc.values.cols - 1) / 2.0, cy = (mc.values.rows - 1) / 2.0;
    const RotatedScorer scorer(mc.values, mc.mask, cx, cy);
    for (const double angle : {0.0, 0.3, -4.7, 35.0, 90.0, -121.4, 179.9}) {
      const RotatedModel rm = rotate_model(mc.values, mc.mask, cx, cy, angle);
      for (const cv::Point2d p : {cv::Point2d(160.2, 120.7), cv::Point2d(101.5, 80.49), cv::Point2d(210.9, 150.1)}) {
        const auto r = scorer.ncc(angle, img8, p.x, p.y);
        ASSERT_TRUE(r) << mc.name << " at " << angle;
        const int left = int(std::lround(p.x - rm.center_x)), top = int(std::lround(p.y - rm.center_y));
        const double ref = exact_ncc(rm, img8, left, top);
        EXPECT_NEAR(*r, ref, 3e-3) << mc.name << " at " << angle << " deg, (" << p.x << ", " << p.y << ")";
      }
    }
  }
}

// The definition spelled out in double precision: every pixel of the turned
// box, the model sampled with normalised bilinear weights at the exact
// position, valid where most weight falls on model pixels (the rectangle's
// own bounds without a mask; a sample on the edge counts), correlated with the image at the placement.
double reference_ncc(const cv::Mat& values, const cv::Mat& mask, double cx, double cy, double angle,
                     const cv::Mat& img8, double x, double y) {
  const RotationBox rb = rotation_box(values.cols, values.rows, cx, cy, angle);
  const long ox = std::lround(x - rb.cx), oy = std::lround(y - rb.cy);
  const bool full = cv::countNonZero(mask) == int(mask.total());
  auto at = [&](int u, int v, bool m) -> double {
    if (u < 0 || v < 0 || u >= values.cols || v >= values.rows || !mask.at<uchar>(v, u)) return 0.0;
    return m ? 1.0 : values.at<float>(v, u);
  };
  double t = 0, tt = 0, i = 0, ii = 0, ti = 0, n = 0;
  for (int by = 0; by < rb.height; ++by)
    for (int bx = 0; bx < rb.width; ++bx) {
      const double u = rb.inv(0, 0) * bx + rb.inv(0, 1) * by + rb.inv(0, 2);
      const double v = rb.inv(1, 0) * bx + rb.inv(1, 1) * by + rb.inv(1, 2);
      const int u0 = int(std::floor(u)), v0 = int(std::floor(v));
      const double a = u - u0, b = v - v0;
      double wm = 0, wv = 0;
      for (int dv = 0; dv <= 1; ++dv)
        for (int du = 0; du <= 1; ++du) {
          const double w = (du ? a : 1 - a) * (dv ? b : 1 - b);
          wm += w * at(u0 + du, v0 + dv, true), wv += w * at(u0 + du, v0 + dv, false);
        }
      const double tie = 1e-4;  // samples exactly on an edge count
      const bool inside =
          u >= -0.5 - tie && u <= values.cols - 0.5 + tie && v >= -0.5 - tie && v <= values.rows - 0.5 + tie;
      if (!(full ? inside : inside && wm >= 0.5 - tie)) continue;
      const double tv = wv / wm, p = img8.at<uchar>(int(oy) + by, int(ox) + bx);
      t += tv, tt += tv * tv, i += p, ii += p * p, ti += tv * p, n += 1;
    }
  return (ti - t * i / n) / std::sqrt((tt - t * t / n) * (ii - i * i / n));
}

TEST(RotatedScorer, IsTheDefinitionInDoublePrecision) {
  cv::Mat img8;
  smooth_noise({320, 240}, 12).convertTo(img8, CV_8U);
  for (const ModelCase& mc : models()) {
    const double cx = (mc.values.cols - 1) / 2.0, cy = (mc.values.rows - 1) / 2.0;
    const RotatedScorer scorer(mc.values, mc.mask, cx, cy);
    for (const double angle : {0.0, 0.3, -4.7, 35.0, 90.0, -121.4, 179.9})
      for (const cv::Point2d p : {cv::Point2d(160.2, 120.7), cv::Point2d(101.5, 80.49)}) {
        const auto r = scorer.ncc(angle, img8, p.x, p.y);
        ASSERT_TRUE(r);
        EXPECT_NEAR(*r, reference_ncc(mc.values, mc.mask, cx, cy, angle, img8, p.x, p.y), 2e-5)
            << mc.name << " at " << angle << " deg";
      }
  }
}

// A copy of the turned model scores 1 where it was put, and less a pixel off.
TEST(RotatedScorer, ATurnedCopyScoresOne) {
  for (const ModelCase& mc : models()) {
    const double cx = (mc.values.cols - 1) / 2.0, cy = (mc.values.rows - 1) / 2.0;
    const RotatedScorer scorer(mc.values, mc.mask, cx, cy);
    const double angle = 23.0;
    const RotatedModel rm = rotate_model(mc.values, mc.mask, cx, cy, angle);
    cv::Mat img8;
    smooth_noise({200, 160}, 5).convertTo(img8, CV_8U);
    const int left = 60, top = 40;
    for (int y = 0; y < rm.values.rows; ++y)
      for (int x = 0; x < rm.values.cols; ++x)
        if (rm.valid.at<uchar>(y, x))
          img8.at<uchar>(top + y, left + x) = cv::saturate_cast<uchar>(rm.values.at<float>(y, x));
    const auto r = scorer.ncc(angle, img8, left + rm.center_x, top + rm.center_y);
    ASSERT_TRUE(r);
    EXPECT_GT(*r, 0.999) << mc.name;
    const auto off = scorer.ncc(angle, img8, left + rm.center_x + 1, top + rm.center_y);
    ASSERT_TRUE(off);
    EXPECT_LT(*off, *r - 0.01) << mc.name;
  }
}

// A turned box that leaves the image is not scored here (the caller clamps).
TEST(RotatedScorer, NothingWhenTheBoxLeavesTheImage) {
  const ModelCase mc = models()[0];
  const RotatedScorer scorer(mc.values, mc.mask, 40, 25.5);
  const cv::Mat img8(120, 160, CV_8U, cv::Scalar(9));
  EXPECT_FALSE(scorer.ncc(30, img8, 10, 60));
  EXPECT_FALSE(scorer.ncc(30, img8, 80, 115));
  EXPECT_TRUE(scorer.ncc(30, img8, 80, 60));
  EXPECT_EQ(*scorer.ncc(30, img8, 80, 60), 0.0);  // a flat patch scores 0, never NaN
  EXPECT_FALSE(RotatedScorer().ncc(0, img8, 80, 60));
}

}  // namespace
}  // namespace multiscope::match
