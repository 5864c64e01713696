#include "multiscope/filter/edges.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::filter {

namespace {
void check(const cv::Mat& m, const char* step) {
  if (m.empty() || m.type() != CV_8UC1) throw InputError(std::string(step) + ": expected a non-empty 8-bit grey image");
}
}  // namespace

cv::Mat edges(const cv::Mat& grey8, const EdgeOptions& o) {
  check(grey8, "edges");
  cv::Mat out;
  if (o.method == EdgeMethod::canny) {
    if (o.aperture != 3 && o.aperture != 5 && o.aperture != 7) throw InputError("edges: aperture: must be 3, 5 or 7");
    if (!(o.low >= 0 && o.high >= o.low)) throw InputError("edges: low, high: need 0 <= low <= high");
    cv::Canny(grey8, out, o.low, o.high, o.aperture, true);
    return out;
  }
  if (o.aperture != 1 && o.aperture != 3 && o.aperture != 5 && o.aperture != 7)
    throw InputError("edges: aperture: must be 1, 3, 5 or 7");
  // A step of h gives (sum of the derivative taps on one side) x (sum of the
  // smoothing taps) x h; divide that out.
  cv::Mat kd, ks;
  cv::getDerivKernels(kd, ks, 1, 0, o.aperture, false, CV_64F);
  double pos = 0;
  for (int i = 0; i < kd.rows; ++i) pos += std::max(0.0, kd.at<double>(i));
  const double gain = pos * cv::sum(ks)[0];
  cv::Mat gx, gy, mag;
  cv::Sobel(grey8, gx, CV_32F, 1, 0, o.aperture);
  cv::Sobel(grey8, gy, CV_32F, 0, 1, o.aperture);
  cv::magnitude(gx, gy, mag);
  mag.convertTo(out, CV_8U, 1.0 / gain);
  return out;
}

}  // namespace multiscope::filter
