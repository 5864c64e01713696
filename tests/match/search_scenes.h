#pragma once
// Scenes for the matcher's tests: exact box downsampling, noise, pasting a
// model (masked, or turned and blended), masks, and a pose's sanity.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>

#include "multiscope/match/ncc_search.h"

namespace multiscope::testing {

constexpr match::AngleRange kFullCircle{-180.0, 180.0};

inline double angle_error(double a, double b) { return std::abs(match::wrap_deg(a - b)); }

// Integer box downsampling: small pixel i is the exact mean of big pixels
// [k i, k (i + 1)), so a crop of the big image at offset o shifts the small
// image by exactly o / k px, with no interpolation bias.
inline cv::Mat box_down(const cv::Mat& big, int k) {
  CV_Assert(big.cols % k == 0 && big.rows % k == 0);
  cv::Mat f, small, out;
  big.convertTo(f, CV_32F);
  cv::resize(f, small, cv::Size(big.cols / k, big.rows / k), 0, 0, cv::INTER_AREA);
  small.convertTo(out, CV_8U);
  return out;
}

inline cv::Mat add_noise(const cv::Mat& img8, double sigma, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat f, n(img8.size(), CV_32F), out;
  img8.convertTo(f, CV_32F);
  rng.fill(n, cv::RNG::NORMAL, 0.0, sigma);
  f += n;
  f.convertTo(out, CV_8U);
  return out;
}

// Copies the model pixels (mask non-zero, or all) into the scene with the
// model box's top-left at (left, top); everything else keeps the scene.
inline void paste(cv::Mat& scene, const cv::Mat& model, const cv::Mat& mask, int left, int top) {
  model.copyTo(scene(cv::Rect(left, top, model.cols, model.rows)), mask);
}

// Renders the model into the scene with its centre ((w-1)/2, (h-1)/2) at
// (x, y), turned by angle_deg counter-clockwise (getRotationMatrix2D), blended
// at the edges.
inline void paste_rotated(cv::Mat& scene, const cv::Mat& model, double x, double y, double angle_deg) {
  const cv::Point2f c(float((model.cols - 1) / 2.0), float((model.rows - 1) / 2.0));
  cv::Mat m = cv::getRotationMatrix2D(c, angle_deg, 1.0);
  m.at<double>(0, 2) += x - c.x;
  m.at<double>(1, 2) += y - c.y;
  cv::Mat mf, vals, ones(model.size(), CV_32F, cv::Scalar(1)), w;
  model.convertTo(mf, CV_32F);
  cv::warpAffine(mf, vals, m, scene.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::warpAffine(ones, w, m, scene.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::Mat sf;
  scene.convertTo(sf, CV_32F);
  cv::Mat out = vals.mul(w) + sf.mul(1.0 - w);
  out.convertTo(scene, CV_8U);
}

inline cv::Mat ellipse_mask(cv::Size s, bool with_hole) {
  cv::Mat m(s, CV_8UC1, cv::Scalar(0));
  cv::ellipse(m, cv::Point(s.width / 2, s.height / 2), cv::Size(s.width * 9 / 20, s.height * 9 / 20), 0, 0, 360,
              cv::Scalar(255), cv::FILLED);
  if (with_hole)
    cv::rectangle(m, cv::Rect(s.width / 3, s.height / 3, std::max(1, s.width / 5), std::max(1, s.height / 4)),
                  cv::Scalar(0), cv::FILLED);
  return m;
}

inline bool finite(const match::Match& m) {
  return std::isfinite(m.x) && std::isfinite(m.y) && std::isfinite(m.angle_deg) && std::isfinite(m.score) &&
         std::isfinite(m.r);
}

// ---------------------------------------------------------------------------

}  // namespace multiscope::testing
