#include "multiscope/match/template_variant.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace multiscope::match {

namespace {
constexpr double kPi = 3.14159265358979323846;

RotatedModel trimmed(const cv::Mat& values, const cv::Mat& valid, double cx, double cy) {
  cv::Rect box = cv::boundingRect(valid);
  RotatedModel rm;
  if (box.area() == 0) return rm;
  rm.values = values(box).clone();
  rm.valid = valid(box).clone();
  rm.center_x = cx - box.x;
  rm.center_y = cy - box.y;
  return rm;
}
}  // namespace

RotatedModel rotate_model(const cv::Mat& values32f, const cv::Mat& mask8, double cx, double cy,
                          double angle_deg) {
  CV_Assert(values32f.type() == CV_32FC1 && mask8.type() == CV_8UC1 && values32f.size() == mask8.size());
  if (angle_deg == 0.0) return trimmed(values32f, mask8, cx, cy);

  const double a = angle_deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
  // Forward (model -> screen) is q = [c s; -s c] d, the matrix of getRotationMatrix2D.
  double qx_min = 1e300, qx_max = -1e300, qy_min = 1e300, qy_max = -1e300;
  for (double u : {-0.5, values32f.cols - 0.5})
    for (double v : {-0.5, values32f.rows - 0.5}) {
      const double dx = u - cx, dy = v - cy;
      const double qx = c * dx + s * dy, qy = -s * dx + c * dy;
      qx_min = std::min(qx_min, qx), qx_max = std::max(qx_max, qx);
      qy_min = std::min(qy_min, qy), qy_max = std::max(qy_max, qy);
    }
  const double fx = cx - std::floor(cx), fy = cy - std::floor(cy);
  const double bcx = std::ceil(-qx_min) + 1 + fx, bcy = std::ceil(-qy_min) + 1 + fy;
  const int bw = int(std::ceil(qx_max + bcx)) + 2, bh = int(std::ceil(qy_max + bcy)) + 2;

  // Box -> model (inverse map): d = [c -s; s c] q.
  cv::Matx23d inv(c, -s, cx - (c * bcx - s * bcy), s, c, cy - (s * bcx + c * bcy));
  cv::Mat m32, vm32;
  mask8.convertTo(m32, CV_32F, 1.0 / 255.0);
  cv::threshold(m32, m32, 0.0, 1.0, cv::THRESH_BINARY);
  cv::multiply(values32f, m32, vm32);
  cv::Mat wv, wm;
  const int flags = cv::INTER_LINEAR | cv::WARP_INVERSE_MAP;
  cv::warpAffine(vm32, wv, inv, cv::Size(bw, bh), flags, cv::BORDER_CONSTANT, 0);
  cv::warpAffine(m32, wm, inv, cv::Size(bw, bh), flags, cv::BORDER_CONSTANT, 0);
  cv::Mat valid(bh, bw, CV_8UC1), values(bh, bw, CV_32FC1);
  for (int y = 0; y < bh; ++y) {
    const float* pv = wv.ptr<float>(y);
    const float* pm = wm.ptr<float>(y);
    uchar* pvalid = valid.ptr<uchar>(y);
    float* out = values.ptr<float>(y);
    for (int x = 0; x < bw; ++x) {
      const bool ok = pm[x] >= 0.5f;
      pvalid[x] = ok ? 255 : 0;
      out[x] = ok ? pv[x] / pm[x] : 0.f;
    }
  }
  return trimmed(values, valid, bcx, bcy);
}

TemplateVariant make_variant(const RotatedModel& rm, double angle_deg) {
  TemplateVariant v;
  v.angle_deg = angle_deg;
  v.width = rm.values.cols;
  v.height = rm.values.rows;
  v.center_x = rm.center_x;
  v.center_y = rm.center_y;
  v.stride = (v.width + 15) / 16 * 16;
  v.coef.assign(size_t(v.stride) * v.height, 0);
  v.mask.assign(size_t(v.stride) * v.height, 0);
  if (v.width == 0) return v;

  double sum = 0;
  int64_t n = 0;
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x)
      if (rm.valid.at<uchar>(y, x)) sum += rm.values.at<float>(y, x), ++n;
  const double mean = n ? sum / double(n) : 0.0;
  double max_dev = 0;
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x)
      if (rm.valid.at<uchar>(y, x)) max_dev = std::max(max_dev, std::abs(rm.values.at<float>(y, x) - mean));
  // r does not depend on the scale, so use as much of the int16 range as the
  // kernel's overflow bound allows.
  const double scale = max_dev > 0 ? std::min(16.0, kMaxCoef / max_dev) : 1.0;
  int64_t cs = 0, cq = 0;
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x) {
      if (!rm.valid.at<uchar>(y, x)) continue;
      const int q = int(std::lround((rm.values.at<float>(y, x) - mean) * scale));
      v.coef[size_t(y) * v.stride + x] = int16_t(q);
      v.mask[size_t(y) * v.stride + x] = -1;
      cs += q;
      cq += int64_t(q) * q;
    }
  v.count = n;
  v.coef_sum = cs;
  v.coef_var = double(n) * double(cq) - double(cs) * double(cs);
  return v;
}

double exact_ncc(const RotatedModel& rm, const cv::Mat& img8, int left, int top) {
  // Two passes (means, then centred sums) so an exact copy gives r = 1 to the
  // last digit rather than 1 - cancellation error.
  double st = 0, si = 0;
  int64_t n = 0;
  for (int y = 0; y < rm.values.rows; ++y) {
    const float* t = rm.values.ptr<float>(y);
    const uchar* m = rm.valid.ptr<uchar>(y);
    const uchar* p = img8.ptr<uchar>(top + y) + left;
    for (int x = 0; x < rm.values.cols; ++x)
      if (m[x]) st += t[x], si += p[x], ++n;
  }
  if (n == 0) return 0.0;
  const double mt = st / double(n), mi = si / double(n);
  double stt = 0, sii = 0, sti = 0;
  for (int y = 0; y < rm.values.rows; ++y) {
    const float* t = rm.values.ptr<float>(y);
    const uchar* m = rm.valid.ptr<uchar>(y);
    const uchar* p = img8.ptr<uchar>(top + y) + left;
    for (int x = 0; x < rm.values.cols; ++x) {
      if (!m[x]) continue;
      const double a = t[x] - mt, b = p[x] - mi;
      stt += a * a, sii += b * b, sti += a * b;
    }
  }
  if (stt <= 1e-9 * double(n) || sii <= 1e-9 * double(n)) return 0.0;
  return std::clamp(sti / std::sqrt(stt * sii), -1.0, 1.0);
}

}  // namespace multiscope::match
