#pragma once
// Real photographs for the matcher's benchmarks: the ITK, scikit-image and
// OpenCV images the tests use (unpacked by scripts/fetch-test-data.sh, never
// committed). A scene is a photograph turned and shifted (bilinear, reflected
// border, so the background is the photograph's own texture) with grey-level
// noise of sigma 2; the model is a patch cut from the unturned photograph.
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "common/testdata.h"

namespace multiscope::bench {

inline constexpr const char* kItkDir = "usr/share/doc/insighttoolkit5-examples/examples/Data";
inline constexpr const char* kSkimageDir = "usr/lib/python3/dist-packages/skimage/data";
inline constexpr const char* kOpenCvDir = "usr/share/doc/opencv-doc/examples/data";

// A photograph cut (or reflected out) to `size` from its top-left `at`; empty
// when the file is absent.
inline cv::Mat photo(const char* dir, const char* name, cv::Size size = {}, cv::Point at = {}) {
  cv::Mat p = testing::read_testdata_or_empty(dir, name);
  if (p.empty() || size.area() == 0) return p;
  cv::Mat big;
  cv::copyMakeBorder(p, big, 0, std::max(0, at.y + size.height - p.rows), 0, std::max(0, at.x + size.width - p.cols),
                     cv::BORDER_REFLECT_101);
  return big(cv::Rect(at, size)).clone();
}

struct PhotoScene {
  cv::Mat model, image;
  double x = 0, y = 0, angle_deg = 0;  // where the model's centre lies in the image, and its turn
};

// The model `box` of `src`; the image is `src` turned by angle_deg about the
// box centre, which lands at (cx, cy) of an image of `size`, plus noise.
inline PhotoScene photo_scene(const cv::Mat& src, cv::Rect box, cv::Size size, double cx, double cy, double angle_deg,
                              double noise_sigma = 2.0, uint64_t seed = 5) {
  PhotoScene s;
  if (src.empty()) return s;
  s.model = src(box).clone();
  const double sx = box.x + (box.width - 1) / 2.0, sy = box.y + (box.height - 1) / 2.0;
  cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(float(sx), float(sy)), angle_deg, 1.0);
  m.at<double>(0, 2) += cx - sx;
  m.at<double>(1, 2) += cy - sy;
  cv::Mat f;
  cv::warpAffine(src, f, m, size, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  f.convertTo(f, CV_32F);
  if (noise_sigma > 0) {
    cv::Mat n(f.size(), CV_32F);
    cv::RNG(seed).fill(n, cv::RNG::NORMAL, 0, noise_sigma);
    f += n;
  }
  f.convertTo(s.image, CV_8U);
  s.x = cx, s.y = cy, s.angle_deg = angle_deg;
  return s;
}

}  // namespace multiscope::bench
