#include "multiscope/filter/levels.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "multiscope/common/error.h"

namespace multiscope::filter {

cv::Mat levels_table(const Levels& levels) {
  if (!(levels.white > levels.black)) {
    std::ostringstream ss;
    ss << "levels: white (" << levels.white << ") must be greater than black (" << levels.black << ")";
    throw InputError(ss.str());
  }
  cv::Mat lut(1, 256, CV_8U);
  const double scale = 255.0 / (levels.white - levels.black);
  for (int v = 0; v < 256; ++v) {
    const double out = std::floor((v - levels.black) * scale + 0.5);
    lut.at<uchar>(v) = uchar(std::clamp(out, 0.0, 255.0));
  }
  return lut;
}

cv::Mat apply_levels(const cv::Mat& grey8, const Levels& levels) {
  if (grey8.empty() || grey8.type() != CV_8UC1) throw InputError("levels: expected a non-empty 8-bit grey image");
  cv::Mat out;
  cv::LUT(grey8, levels_table(levels), out);
  return out;
}

Levels levels_from_gain(double gain, double offset) {
  if (!(gain > 0)) throw InputError("levels: gain must be positive");
  return {-offset / gain, (255.0 - offset) / gain};
}

Levels auto_levels(const Histogram& histogram, const AutoLevelsOptions& options) {
  const int lo = percentile_level(histogram.bins, options.low_percent);
  const int hi = percentile_level(histogram.bins, options.high_percent);
  if (hi <= lo) return {};
  return {double(lo), double(hi)};
}

cv::Mat equalize(const cv::Mat& grey8) {
  if (grey8.empty() || grey8.type() != CV_8UC1) throw InputError("equalize: expected a non-empty 8-bit grey image");
  cv::Mat out;
  cv::equalizeHist(grey8, out);
  return out;
}

}  // namespace multiscope::filter
