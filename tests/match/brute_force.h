#pragma once
// Test-only reference: exhaustive normalised correlation (eq. 3.4) at angle 0,
// in double precision, over every integer placement of the model. Written to
// be obviously correct, not fast; the matcher is compared against it.
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>

namespace multiscope::testing {

struct BruteForceBest {
  bool found = false;
  int left = 0, top = 0;  // top-left of the model box in the image
  double x = 0, y = 0;    // model centre in the image, (w-1)/2, (h-1)/2 from the box corner
  double r = -2;
};

// r of the model (8-bit grey, mask non-zero = model pixel, empty = all) with
// its box's top-left at (left, top). Only model pixels count; they must all lie
// inside the image (nullopt otherwise). A flat image patch gives 0.
inline std::optional<double> ncc_at(const cv::Mat& model8, const cv::Mat& mask8, const cv::Mat& image8, int left,
                                    int top) {
  CV_Assert(model8.type() == CV_8UC1 && image8.type() == CV_8UC1);
  CV_Assert(mask8.empty() || (mask8.type() == CV_8UC1 && mask8.size() == model8.size()));
  auto on = [&](int x, int y) { return mask8.empty() || mask8.at<uchar>(y, x) != 0; };
  // Means first, then centred sums: no cancellation.
  double st = 0, si = 0;
  int64_t n = 0;
  for (int y = 0; y < model8.rows; ++y)
    for (int x = 0; x < model8.cols; ++x) {
      if (!on(x, y)) continue;
      const int ix = left + x, iy = top + y;
      if (ix < 0 || iy < 0 || ix >= image8.cols || iy >= image8.rows) return std::nullopt;
      st += model8.at<uchar>(y, x);
      si += image8.at<uchar>(iy, ix);
      ++n;
    }
  if (n == 0) return std::nullopt;
  const double mt = st / double(n), mi = si / double(n);
  double stt = 0, sii = 0, sti = 0;
  for (int y = 0; y < model8.rows; ++y)
    for (int x = 0; x < model8.cols; ++x) {
      if (!on(x, y)) continue;
      const double a = model8.at<uchar>(y, x) - mt, b = image8.at<uchar>(top + y, left + x) - mi;
      stt += a * a, sii += b * b, sti += a * b;
    }
  if (stt <= 0 || sii <= 0) return 0.0;
  return sti / std::sqrt(stt * sii);
}

// The best placement over every integer placement whose model pixels lie in
// the image and whose centre pixel (floor(x + 0.5), floor(y + 0.5)) lies in
// `region` (when given). Same r as ncc_at, computed with exact integer image
// sums so that it is fast enough to run over whole images.
inline BruteForceBest brute_force_best(const cv::Mat& model8, const cv::Mat& mask8, const cv::Mat& image8,
                                       std::optional<cv::Rect> region = std::nullopt) {
  CV_Assert(model8.type() == CV_8UC1 && image8.type() == CV_8UC1);
  const cv::Mat mask = mask8.empty() ? cv::Mat(model8.size(), CV_8UC1, cv::Scalar(255)) : mask8;
  const cv::Rect support = cv::boundingRect(mask);
  BruteForceBest best;
  if (support.area() == 0) return best;
  // Centred model values on the support; everything else weighs 0.
  int64_t n = 0;
  double st = 0;
  for (int y = 0; y < model8.rows; ++y)
    for (int x = 0; x < model8.cols; ++x)
      if (mask.at<uchar>(y, x)) st += model8.at<uchar>(y, x), ++n;
  const double mt = st / double(n);
  cv::Mat tc(model8.size(), CV_64F, cv::Scalar(0));
  double stt = 0;
  for (int y = 0; y < model8.rows; ++y)
    for (int x = 0; x < model8.cols; ++x)
      if (mask.at<uchar>(y, x)) {
        const double a = model8.at<uchar>(y, x) - mt;
        tc.at<double>(y, x) = a;
        stt += a * a;
      }
  const double cx = (model8.cols - 1) / 2.0, cy = (model8.rows - 1) / 2.0;
  for (int top = -support.y; top + support.y + support.height <= image8.rows; ++top)
    for (int left = -support.x; left + support.x + support.width <= image8.cols; ++left) {
      const double x = left + cx, y = top + cy;
      if (region) {
        const cv::Point p(int(std::floor(x + 0.5)), int(std::floor(y + 0.5)));
        if (!region->contains(p)) continue;
      }
      double sti = 0;
      int64_t si = 0, sii = 0;
      for (int v = support.y; v < support.y + support.height; ++v) {
        const uchar* m = mask.ptr<uchar>(v);
        const double* t = tc.ptr<double>(v);
        const uchar* p = image8.ptr<uchar>(top + v) + left;
        for (int u = support.x; u < support.x + support.width; ++u) {
          if (!m[u]) continue;
          sti += t[u] * p[u];  // sum t' (i - mean i) = sum t' i, as sum t' = 0
          si += p[u];
          sii += int64_t(p[u]) * p[u];
        }
      }
      const int64_t d = n * sii - si * si;  // n^2 var(i), exact
      const double r = d <= 0 ? 0.0 : sti / std::sqrt(stt * double(d) / double(n));
      if (!best.found || r > best.r) best = {true, left, top, x, y, r};
    }
  return best;
}

// Eq. 3.5.
inline double score_of(double r) { return r > 0 ? r * r * 100.0 : 0.0; }

}  // namespace multiscope::testing
