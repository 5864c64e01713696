#pragma once
// Box (2x2 mean) pyramids. A level-l pixel i covers level-0 pixels
// [2^l i, 2^l (i+1)), so its centre sits at 2^l i + (2^l - 1) / 2 in level-0
// coordinates; the two helpers below convert positions between levels.
// A box pyramid (not cv::buildPyramid's Gaussian) keeps that mapping exact and
// costs a fifth as much.
#include <opencv2/core.hpp>
#include <vector>

namespace multiscope::image {

// Level-l coordinate -> level-0 coordinate (pixel centres at integers).
inline double to_level0(double x_l, int level) {
  const double s = double(1 << level);
  return s * x_l + (s - 1.0) / 2.0;
}
// Level-0 coordinate -> level-l coordinate.
inline double from_level0(double x0, int level) {
  const double s = double(1 << level);
  return (x0 - (s - 1.0) / 2.0) / s;
}

// Halves an 8-bit grey image by 2x2 means (rounded); an odd last row or column
// is dropped, which keeps the coordinate mapping above exact.
void box_halve(const cv::Mat& src8, cv::Mat& dst8);

// Masked halving of a float image: a parent pixel is the mean of its valid
// children and is valid when at least two of its four children are; pixels
// outside the mask never leak into the result. mask is CV_8U, non-zero = valid.
void masked_box_halve(const cv::Mat& src32f, const cv::Mat& mask8, cv::Mat& dst32f, cv::Mat& dst_mask8);

}  // namespace multiscope::image
