#pragma once
// Edge detection (paper Fig. 7): Sobel gradient magnitude or Canny.
#include <opencv2/core.hpp>

namespace multiscope::filter {

enum class EdgeMethod { sobel, canny };

struct EdgeOptions {
  EdgeMethod method = EdgeMethod::sobel;
  int aperture = 3;  // Sobel aperture 1, 3, 5 or 7 (Canny: 3, 5, 7)
  double low = 50;   // Canny hysteresis thresholds, on the L2 gradient
  double high = 150;
};
// sobel: gradient magnitude scaled so that a step of h grey levels gives h;
// canny: a 0/255 edge map.
cv::Mat edges(const cv::Mat& grey8, const EdgeOptions& options = {});

}  // namespace multiscope::filter
