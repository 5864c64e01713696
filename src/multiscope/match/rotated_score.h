#pragma once
// Eq. 3.4 for the full-resolution model turned to any angle, in one pass:
// the same normalised bilinear rotation as rotate_model() and the same
// nearest-pixel placement, but the turned model is never stored; each
// support pixel is interpolated and correlated with the image as it is
// visited, and only the rows' spans that can hold support are visited.
// For the high zoom's IC this costs a seventh of rotating the model with
// cv::warpAffine and then scoring it (bench: BM_Score_turned_match).
#include <opencv2/core.hpp>
#include <optional>

namespace multiscope::match {

class RotatedScorer {
 public:
  RotatedScorer() = default;
  // values32f/mask8: the model; (cx, cy) its centre, as for rotate_model().
  RotatedScorer(const cv::Mat& values32f, const cv::Mat& mask8, double cx, double cy);

  // r of the model turned by angle_deg (and scaled by `scale`) with its
  // centre nearest (x, y) in img8 (CV_8U), as exact_ncc() of rotate_model()
  // would give it up to the interpolation's rounding; nothing when the turned
  // box does not lie inside the image (the caller then clamps and scores the
  // stored way).
  std::optional<double> ncc(double angle_deg, const cv::Mat& img8, double x, double y, double scale = 1.0) const;

  bool empty() const { return w_ == 0; }

 private:
  int w_ = 0, h_ = 0, pw_ = 0;  // model size; padded row length
  double cx_ = 0, cy_ = 0;
  float t_mean_ = 0;           // the model's mean (sums are taken about it)
  bool full_ = false;          // no mask: the support is the turned rectangle
  std::vector<float> vm_, m_;  // value x mask and mask (0/1), one pixel of zeros round
};

}  // namespace multiscope::match
