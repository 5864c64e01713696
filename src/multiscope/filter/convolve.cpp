#include "multiscope/filter/convolve.h"

#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::filter {

namespace {
void check(const cv::Mat& m, const char* step) {
  if (m.empty() || m.type() != CV_8UC1) throw InputError(std::string(step) + ": expected a non-empty 8-bit grey image");
}
}  // namespace

cv::Mat convolve(const cv::Mat& grey8, const ConvolveOptions& o) {
  check(grey8, "convolve");
  cv::Mat out;
  switch (o.kind) {
    case ConvolveKind::gaussian:
      if (!(o.sigma_px > 0)) throw InputError("convolve: sigma: must be positive");
      cv::GaussianBlur(grey8, out, cv::Size(), o.sigma_px, o.sigma_px);
      break;
    case ConvolveKind::box:
      if (o.size_px < 1 || o.size_px % 2 == 0) throw InputError("convolve: size: must be odd and positive");
      cv::blur(grey8, out, cv::Size(o.size_px, o.size_px));
      break;
    case ConvolveKind::sharpen: {
      if (!(o.sigma_px > 0)) throw InputError("convolve: sigma: must be positive");
      cv::Mat blurred;
      cv::GaussianBlur(grey8, blurred, cv::Size(), o.sigma_px, o.sigma_px);
      cv::addWeighted(grey8, 1.0 + o.amount, blurred, -o.amount, 0.0, out);
      break;
    }
    case ConvolveKind::kernel: {
      const cv::Mat& k = o.kernel;
      if (k.empty() || k.cols % 2 == 0 || k.rows % 2 == 0)
        throw InputError("convolve: kernel: must have an odd number of rows and of columns");
      double div = o.divisor;
      if (div == 0) {
        div = cv::sum(k)[0];
        if (div == 0) div = 1;
      }
      cv::filter2D(grey8, out, CV_8U, k / div, cv::Point(-1, -1), o.offset);
      break;
    }
  }
  return out;
}

}  // namespace multiscope::filter
