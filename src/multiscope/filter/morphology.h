#pragma once
// Grey-level and binary morphology (paper §3.1, eq. 3.2, Fig. 7): erosion,
// dilation, opening (erosion then dilation: removes bright single-pixel
// spikes and spurs), closing (dark ones), thinning and thickening. OpenCV
// does the work; pixels outside the image never win a min or max.
#include <opencv2/core.hpp>

namespace multiscope::filter {

enum class ElementShape { rect, cross, ellipse };

struct StructuringElement {
  cv::Size size_px{3, 3};  // odd width and height
  ElementShape shape = ElementShape::rect;
};

// Throw InputError for an empty or non-8-bit image or an even/non-positive size.
cv::Mat erode(const cv::Mat& grey8, const StructuringElement& element = {});
cv::Mat dilate(const cv::Mat& grey8, const StructuringElement& element = {});
cv::Mat open(const cv::Mat& grey8, const StructuringElement& element = {});
cv::Mat close(const cv::Mat& grey8, const StructuringElement& element = {});

// Binary: foreground is grey level >= 128, the result is 0/255.
enum class ThinningMethod { zhang_suen, guo_hall };
// To a one-pixel-wide skeleton (opencv_contrib ximgproc::thinning).
cv::Mat thin(const cv::Mat& grey8, ThinningMethod method = ThinningMethod::zhang_suen);
// `passes` rounds of the eight hit-or-miss thickening elements (the dual of
// thinning: the background thinned): the foreground grows by about a pixel per
// pass but separate parts do not merge.
cv::Mat thicken(const cv::Mat& grey8, int passes = 1);

}  // namespace multiscope::filter
