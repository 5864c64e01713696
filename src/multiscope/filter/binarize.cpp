#include "multiscope/filter/binarize.h"

#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::filter {

namespace {
void check(const cv::Mat& m, const char* step) {
  if (m.empty() || m.type() != CV_8UC1) throw InputError(std::string(step) + ": expected a non-empty 8-bit grey image");
}
}  // namespace

cv::Mat binarize(const cv::Mat& grey8, const BinarizeOptions& o) {
  check(grey8, "binarize");
  const int type = o.invert ? cv::THRESH_BINARY_INV : cv::THRESH_BINARY;
  cv::Mat out;
  switch (o.method) {
    case BinarizeMethod::fixed:
      cv::threshold(grey8, out, o.threshold, 255, type);
      break;
    case BinarizeMethod::otsu:
      cv::threshold(grey8, out, 0, 255, type | cv::THRESH_OTSU);
      break;
    case BinarizeMethod::adaptive:
      if (o.block_px < 3 || o.block_px % 2 == 0) throw InputError("binarize: size: must be odd and >= 3");
      cv::adaptiveThreshold(grey8, out, 255, o.gaussian ? cv::ADAPTIVE_THRESH_GAUSSIAN_C : cv::ADAPTIVE_THRESH_MEAN_C,
                            type, o.block_px, o.offset);
      break;
  }
  return out;
}

}  // namespace multiscope::filter
