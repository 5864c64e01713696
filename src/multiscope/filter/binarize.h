#pragma once
// Binarisation (paper Fig. 7): a fixed threshold, Otsu's, or adaptive
// (local mean), through OpenCV. The result is 0/255.
#include <opencv2/core.hpp>

namespace multiscope::filter {

enum class BinarizeMethod { fixed, otsu, adaptive };

struct BinarizeOptions {
  BinarizeMethod method = BinarizeMethod::otsu;
  double threshold = 128;  // fixed: grey level > threshold becomes 255
  int block_px = 31;       // adaptive: odd neighbourhood side
  double offset = 5;       // adaptive: 255 where the pixel > local mean - offset
  bool gaussian = false;   // adaptive: Gaussian-weighted local mean instead of the box mean
  bool invert = false;     // swap 0 and 255
};
cv::Mat binarize(const cv::Mat& grey8, const BinarizeOptions& options = {});

}  // namespace multiscope::filter
