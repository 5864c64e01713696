#include "multiscope/image/pyramid.h"

#include <opencv2/imgproc.hpp>

namespace multiscope::image {

void box_halve(const cv::Mat& src8, cv::Mat& dst8) {
  CV_Assert(src8.type() == CV_8UC1);
  const int w = src8.cols / 2, h = src8.rows / 2;
  if (w == 0 || h == 0) {
    dst8.release();
    return;
  }
  // INTER_AREA at exactly one half is OpenCV's vectorised 2x2 mean.
  cv::resize(src8(cv::Rect(0, 0, 2 * w, 2 * h)), dst8, cv::Size(w, h), 0, 0, cv::INTER_AREA);
}

void masked_box_halve(const cv::Mat& src32f, const cv::Mat& mask8, cv::Mat& dst32f, cv::Mat& dst_mask8) {
  CV_Assert(src32f.type() == CV_32FC1 && mask8.type() == CV_8UC1 && src32f.size() == mask8.size());
  const int w = src32f.cols / 2, h = src32f.rows / 2;
  dst32f.create(h, w, CV_32FC1);
  dst_mask8.create(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    const float* s0 = src32f.ptr<float>(2 * y);
    const float* s1 = src32f.ptr<float>(2 * y + 1);
    const uchar* m0 = mask8.ptr<uchar>(2 * y);
    const uchar* m1 = mask8.ptr<uchar>(2 * y + 1);
    float* d = dst32f.ptr<float>(y);
    uchar* dm = dst_mask8.ptr<uchar>(y);
    for (int x = 0; x < w; ++x) {
      float sum = 0.f;
      int n = 0;
      for (int k = 0; k < 2; ++k) {
        if (m0[2 * x + k]) sum += s0[2 * x + k], ++n;
        if (m1[2 * x + k]) sum += s1[2 * x + k], ++n;
      }
      d[x] = n ? sum / float(n) : 0.f;
      dm[x] = n >= 2 ? 255 : 0;
    }
  }
}

}  // namespace multiscope::image
