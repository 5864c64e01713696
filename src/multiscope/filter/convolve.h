#pragma once
// Convolution (paper Fig. 7): Gaussian, box, unsharp-mask sharpening, or a
// kernel the user gives, through OpenCV.
#include <opencv2/core.hpp>

namespace multiscope::filter {

enum class ConvolveKind { gaussian, box, sharpen, kernel };

struct ConvolveOptions {
  ConvolveKind kind = ConvolveKind::gaussian;
  double sigma_px = 1.0;  // gaussian; sharpen: the blur that unsharp masking subtracts
  int size_px = 3;        // box: odd side
  double amount = 1.0;    // sharpen: out = in + amount (in - blur)
  cv::Mat kernel;         // kernel: CV_64F, odd sides
  double divisor = 0;     // kernel: the weights are divided by it; 0 = their sum (or 1 if that is 0)
  double offset = 0;      // kernel: added after dividing
};
// Reflected border (OpenCV's default), rounded and saturated to 8 bits.
cv::Mat convolve(const cv::Mat& grey8, const ConvolveOptions& options = {});

}  // namespace multiscope::filter
