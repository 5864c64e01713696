#include "multiscope/match/template_variant.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/match/corr_kernel.h"

namespace multiscope::match {

namespace {
constexpr double kPi = 3.14159265358979323846;

// copy = false: the result views values and valid (buffers made for it).
RotatedModel trimmed(const cv::Mat& values, const cv::Mat& valid, double cx, double cy, bool copy) {
  cv::Rect box = cv::boundingRect(valid);
  RotatedModel rm;
  if (box.area() == 0) return rm;
  rm.values = copy ? values(box).clone() : values(box);
  rm.valid = copy ? valid(box).clone() : valid(box);
  rm.center_x = cx - box.x;
  rm.center_y = cy - box.y;
  return rm;
}
}  // namespace

RotationBox rotation_box(int model_w, int model_h, double cx, double cy, double angle_deg, double scale) {
  const double a = angle_deg * kPi / 180.0, c = scale * std::cos(a), s = scale * std::sin(a);
  // Forward (model -> screen) is q = [c s; -s c] d, the matrix of getRotationMatrix2D.
  double qx_min = 1e300, qx_max = -1e300, qy_min = 1e300, qy_max = -1e300;
  for (double u : {-0.5, model_w - 0.5})
    for (double v : {-0.5, model_h - 0.5}) {
      const double dx = u - cx, dy = v - cy;
      const double qx = c * dx + s * dy, qy = -s * dx + c * dy;
      qx_min = std::min(qx_min, qx), qx_max = std::max(qx_max, qx);
      qy_min = std::min(qy_min, qy), qy_max = std::max(qy_max, qy);
    }
  RotationBox rb;
  const double fx = cx - std::floor(cx), fy = cy - std::floor(cy);
  rb.cx = std::ceil(-qx_min) + 1 + fx, rb.cy = std::ceil(-qy_min) + 1 + fy;
  rb.width = int(std::ceil(qx_max + rb.cx)) + 2, rb.height = int(std::ceil(qy_max + rb.cy)) + 2;
  // Box -> model (inverse map): d = [c -s; s c] q / scale^2 (c, s carry the scale).
  const double ic = c / (scale * scale), is = s / (scale * scale);
  rb.inv = cv::Matx23d(ic, -is, cx - (ic * rb.cx - is * rb.cy), is, ic, cy - (is * rb.cx + ic * rb.cy));
  return rb;
}

RotatedModel rotate_model(const cv::Mat& values32f, const cv::Mat& mask8, double cx, double cy, double angle_deg,
                          double scale) {
  CV_Assert(values32f.type() == CV_32FC1 && mask8.type() == CV_8UC1 && values32f.size() == mask8.size());
  if (angle_deg == 0.0 && scale == 1.0) return trimmed(values32f, mask8, cx, cy, true);

  const RotationBox rb = rotation_box(values32f.cols, values32f.rows, cx, cy, angle_deg, scale);
  const double bcx = rb.cx, bcy = rb.cy;
  const int bw = rb.width, bh = rb.height;
  const cv::Matx23d& inv = rb.inv;
  const int flags = cv::INTER_LINEAR | cv::WARP_INVERSE_MAP;
  cv::Mat valid(bh, bw, CV_8UC1), values(bh, bw, CV_32FC1);
  if (cv::countNonZero(mask8) == int(mask8.total())) {
    // No mask: the support is the rotated model rectangle itself, and
    // replicating the border equals interpolating from inside pixels only.
    cv::Mat wv;
    cv::warpAffine(values32f, wv, inv, cv::Size(bw, bh), flags, cv::BORDER_REPLICATE);
    const float hi_u = float(values32f.cols) - 0.5f, hi_v = float(values32f.rows) - 0.5f;
    const float du = float(inv(0, 0)), dv = float(inv(1, 0));
    for (int y = 0; y < bh; ++y) {
      const float* pv = wv.ptr<float>(y);
      uchar* pvalid = valid.ptr<uchar>(y);
      float* out = values.ptr<float>(y);
      const float u0 = float(inv(0, 1) * y + inv(0, 2)), v0 = float(inv(1, 1) * y + inv(1, 2));
#pragma omp simd
      for (int x = 0; x < bw; ++x) {
        const float u = u0 + du * float(x), v = v0 + dv * float(x);
        const bool ok = u >= -0.5f && u <= hi_u && v >= -0.5f && v <= hi_v;
        pvalid[x] = ok ? 255 : 0;
        out[x] = ok ? pv[x] : 0.f;
      }
    }
    return trimmed(values, valid, bcx, bcy, false);
  }
  // With a mask, normalised interpolation: sum(w T M) / sum(w M), valid where
  // most of the interpolation weight falls on model pixels. T M and M warp
  // together as one two-channel image (one set of interpolation weights).
  cv::Mat src(values32f.size(), CV_32FC2);
  for (int y = 0; y < src.rows; ++y) {
    const float* t = values32f.ptr<float>(y);
    const uchar* m = mask8.ptr<uchar>(y);
    cv::Vec2f* o = src.ptr<cv::Vec2f>(y);
    for (int x = 0; x < src.cols; ++x) o[x] = m[x] ? cv::Vec2f(t[x], 1.f) : cv::Vec2f(0.f, 0.f);
  }
  cv::Mat warped;
  cv::warpAffine(src, warped, inv, cv::Size(bw, bh), flags, cv::BORDER_CONSTANT, 0);
  for (int y = 0; y < bh; ++y) {
    const cv::Vec2f* pw = warped.ptr<cv::Vec2f>(y);
    uchar* pvalid = valid.ptr<uchar>(y);
    float* out = values.ptr<float>(y);
    for (int x = 0; x < bw; ++x) {
      const bool ok = pw[x][1] >= 0.5f;
      pvalid[x] = ok ? 255 : 0;
      out[x] = ok ? pw[x][0] / pw[x][1] : 0.f;
    }
  }
  return trimmed(values, valid, bcx, bcy, false);
}

TemplateVariant make_variant(const RotatedModel& rm, double angle_deg, double scale, bool with_scan_form) {
  TemplateVariant v;
  v.angle_deg = angle_deg;
  v.scale = scale;
  v.width = rm.values.cols;
  v.height = rm.values.rows;
  v.center_x = rm.center_x;
  v.center_y = rm.center_y;
  v.stride = (v.width + 15) / 16 * 16;
  v.coef.assign(size_t(v.stride) * v.height, 0);
  v.mask.assign(size_t(v.stride) * v.height, 0);
  if (v.width == 0) return v;

  double sum = 0, lo = 1e30, hi = -1e30;
  int64_t n = 0;
  bool integral = true;
  for (int y = 0; y < v.height; ++y) {
    const float* t = rm.values.ptr<float>(y);
    const uchar* m = rm.valid.ptr<uchar>(y);
    for (int x = 0; x < v.width; ++x)
      if (m[x]) {
        sum += t[x], ++n;
        lo = std::min(lo, double(t[x])), hi = std::max(hi, double(t[x]));
        integral = integral && t[x] == std::floor(t[x]);
      }
  }
  integral = integral && lo >= 0 && hi <= 255;
  // An unresampled 8-bit model keeps its grey levels as coefficients: then the
  // kernel's integer sums give r exactly (an exact copy scores exactly 100).
  // Otherwise zero-mean values are scaled to use the int16 range.
  const double mean = integral ? 0.0 : (n ? sum / double(n) : 0.0);
  const double max_dev = std::max(hi - mean, mean - lo);
  const double gain = integral ? 1.0 : (max_dev > 0 ? std::min(16.0, kMaxCoef / max_dev) : 1.0);
  v.exact = integral;
  int64_t cs = 0, cq = 0;
  for (int y = 0; y < v.height; ++y) {
    const float* t = rm.values.ptr<float>(y);
    const uchar* m = rm.valid.ptr<uchar>(y);
    int16_t* pc = &v.coef[size_t(y) * v.stride];
    int16_t* pm = &v.mask[size_t(y) * v.stride];
    int run_start = -1;
    for (int x = 0; x <= v.width; ++x) {
      const bool on = x < v.width && m[x];
      if (on && run_start < 0) run_start = x;
      if (!on && run_start >= 0) {
        if (with_scan_form) v.runs.push_back({y, run_start, x});
        run_start = -1;
      }
      if (!on) continue;
      // cvRound: nearest, ties to even, as nearbyint in the default rounding
      // mode, but one instruction (nearbyint is a library call per pixel).
      const int q = cvRound((t[x] - mean) * gain);
      pc[x] = int16_t(q);
      pm[x] = -1;
      if (q != 0 && with_scan_form) v.taps.push_back({x, y, float(q)});
      cs += q;
      cq += int64_t(q) * q;
    }
  }
  v.count = n;
  v.coef_sum = cs;
  v.coef_var = double(n) * double(cq) - double(cs) * double(cs);
  return v;
}

size_t variant_bytes(const TemplateVariant& v) {
  return sizeof(TemplateVariant) + (v.coef.size() + v.mask.size()) * sizeof(int16_t) +
         v.taps.size() * sizeof(TemplateTap) + v.runs.size() * sizeof(TemplateRun);
}

namespace {
struct NccSums {
  double t = 0, i = 0, tt = 0, ii = 0, ti = 0, n = 0;
};
// One row of exact_ncc's sums; row sums in float are exact enough for
// interpolated models (unresampled ones are scored by the integer kernel).
// Compiled twice, for AVX2 and for any x86-64, and chosen by the matcher's own
// switch (use_avx2_fma): not target_clones, whose ifunc resolver runs before
// a sanitizer's runtime exists and which MULTISCOPE_SIMD would not reach.
[[gnu::always_inline]] inline void ncc_row_body(const float* t, const uchar* m, const uchar* p, int w, NccSums& s) {
  float st = 0, si = 0, stt = 0, sii = 0, sti = 0, n = 0;
#pragma omp simd reduction(+ : st, si, stt, sii, sti, n)
  for (int x = 0; x < w; ++x) {
    const float on = m[x] ? 1.f : 0.f;
    const float a = t[x] * on, b = float(p[x]) * on;
    st += a, si += b, stt += a * a, sii += b * b, sti += a * b, n += on;
  }
  s.t += st, s.i += si, s.tt += stt, s.ii += sii, s.ti += sti, s.n += n;
}

void ncc_row_portable(const float* t, const uchar* m, const uchar* p, int w, NccSums& s) {
  ncc_row_body(t, m, p, w, s);
}
#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx2"))) void ncc_row_avx2(const float* t, const uchar* m, const uchar* p, int w, NccSums& s) {
  ncc_row_body(t, m, p, w, s);
}
#else
void ncc_row_avx2(const float* t, const uchar* m, const uchar* p, int w, NccSums& s) { ncc_row_body(t, m, p, w, s); }
#endif
}  // namespace

double exact_ncc(const RotatedModel& rm, const cv::Mat& img8, int left, int top) {
  NccSums s;
  const auto row = use_avx2_fma() ? ncc_row_avx2 : ncc_row_portable;
  for (int y = 0; y < rm.values.rows; ++y)
    row(rm.values.ptr<float>(y), rm.valid.ptr<uchar>(y), img8.ptr<uchar>(top + y) + left, rm.values.cols, s);
  if (s.n == 0) return 0.0;
  const double vt = s.tt - s.t * s.t / s.n, vi = s.ii - s.i * s.i / s.n;
  if (vt <= 1e-6 * s.n || vi <= 1e-6 * s.n) return 0.0;
  return std::clamp((s.ti - s.t * s.i / s.n) / std::sqrt(vt * vi), -1.0, 1.0);
}

}  // namespace multiscope::match
