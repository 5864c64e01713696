#include "multiscope/match/placement_scan.h"

#include <algorithm>
#include <cmath>

#include "multiscope/match/corr_kernel.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace multiscope::match {

namespace {
// Rows are padded so a sweep may run up to this many positions past the last
// valid one (results there are computed and dropped).
constexpr int kPad = 32;
}  // namespace

ScanImage make_scan_image(const cv::Mat& img8) {
  ScanImage s;
  s.w = img8.cols, s.h = img8.rows;
  s.values = cv::Mat::zeros(s.h, s.w + kPad, CV_32F);
  img8.convertTo(s.values(cv::Rect(0, 0, s.w, s.h)), CV_32F);
  const size_t ps = size_t(s.w + 1 + kPad);
  s.sum.assign(ps * s.h, 0);
  s.sq.assign(ps * s.h, 0);
  for (int y = 0; y < s.h; ++y) {
    const uchar* p = img8.ptr<uchar>(y);
    int32_t* a = &s.sum[size_t(y) * ps];
    int32_t* b = &s.sq[size_t(y) * ps];
    for (int x = 0; x < s.w; ++x) a[x + 1] = a[x] + p[x], b[x + 1] = b[x] + int32_t(p[x]) * p[x];
    for (int x = s.w + 1; x < int(ps); ++x) a[x] = a[s.w], b[x] = b[s.w];
  }
  return s;
}

namespace {

inline float finish(const TemplateVariant& v, double cvar_sqrt, float dot, int64_t s1, int64_t s2) {
  const double cnt = double(v.count);
  const double d = cnt * double(s2) - double(s1) * double(s1);
  const double num = cnt * double(dot) - double(v.coef_sum) * double(s1);
  return d > 0.0 && cvar_sqrt > 0.0 ? float(num / (cvar_sqrt * std::sqrt(d))) : 0.f;
}

void scan_row_portable(const ScanImage& img, const TemplateVariant& v, int x0, int n, int y, float* out) {
  const size_t stride = img.values.step1(), ps = size_t(img.w + 1 + kPad);
  const float* base = img.values.ptr<float>(y) + x0;
  const double cvar_sqrt = std::sqrt(v.coef_var);
  for (int i = 0; i < n; ++i) {
    float dot = 0.f;
    for (const TemplateTap& t : v.taps) dot += t.coef * base[size_t(t.dy) * stride + t.dx + i];
    int64_t s1 = 0, s2 = 0;
    for (const TemplateRun& r : v.runs) {
      const int32_t* a = &img.sum[size_t(y + r.dy) * ps + x0 + i];
      const int32_t* b = &img.sq[size_t(y + r.dy) * ps + x0 + i];
      s1 += a[r.x1] - a[r.x0];
      s2 += b[r.x1] - b[r.x0];
    }
    out[i] = finish(v, cvar_sqrt, dot, s1, s2);
  }
}

#if defined(__x86_64__)
// finish() for 32 positions, four at a time in double (the same operations;
// the scalar divisions and square roots were the scan's largest cost).
__attribute__((target("avx2,fma"))) void finish_avx2(const TemplateVariant& v, double cvar_sqrt, const float* dot,
                                                     const int32_t* s1, const int32_t* s2, float* out) {
  const __m256d cnt = _mm256_set1_pd(double(v.count)), csum = _mm256_set1_pd(double(v.coef_sum));
  const __m256d cv = _mm256_set1_pd(cvar_sqrt), zero = _mm256_setzero_pd();
  const __m256d cv_ok = _mm256_cmp_pd(cv, zero, _CMP_GT_OQ);
  for (int i = 0; i < 32; i += 4) {
    const __m256d t = _mm256_cvtps_pd(_mm_load_ps(dot + i));
    const __m256d a = _mm256_cvtepi32_pd(_mm_load_si128(reinterpret_cast<const __m128i*>(s1 + i)));
    const __m256d q = _mm256_cvtepi32_pd(_mm_load_si128(reinterpret_cast<const __m128i*>(s2 + i)));
    const __m256d d = _mm256_sub_pd(_mm256_mul_pd(cnt, q), _mm256_mul_pd(a, a));
    const __m256d num = _mm256_sub_pd(_mm256_mul_pd(cnt, t), _mm256_mul_pd(csum, a));
    const __m256d r = _mm256_div_pd(num, _mm256_mul_pd(cv, _mm256_sqrt_pd(_mm256_max_pd(d, zero))));
    // 0 on a flat patch (and no inf or NaN from its division).
    const __m256d ok = _mm256_and_pd(_mm256_cmp_pd(d, zero, _CMP_GT_OQ), cv_ok);
    _mm_storeu_ps(out + i, _mm256_cvtpd_ps(_mm256_and_pd(r, ok)));
  }
}

// 32 positions per pass: four 8-lane accumulators share each broadcast
// coefficient. Sums of I and I^2 over one row's run fit int32 exactly.
__attribute__((target("avx2,fma"))) void scan_row_avx2(const ScanImage& img, const TemplateVariant& v, int x0, int n,
                                                       int y, float* out) {
  const size_t stride = img.values.step1(), ps = size_t(img.w + 1 + kPad);
  const double cvar_sqrt = std::sqrt(v.coef_var);
  alignas(32) float dot[32];
  alignas(32) int32_t s1[32], s2[32];
  for (int b0 = 0; b0 < n; b0 += 32) {
    const float* base = img.values.ptr<float>(y) + x0 + b0;
    __m256 d0 = _mm256_setzero_ps(), d1 = d0, d2 = d0, d3 = d0;
    for (const TemplateTap& t : v.taps) {
      const float* p = base + size_t(t.dy) * stride + t.dx;
      const __m256 c = _mm256_set1_ps(t.coef);
      d0 = _mm256_fmadd_ps(c, _mm256_loadu_ps(p), d0);
      d1 = _mm256_fmadd_ps(c, _mm256_loadu_ps(p + 8), d1);
      d2 = _mm256_fmadd_ps(c, _mm256_loadu_ps(p + 16), d2);
      d3 = _mm256_fmadd_ps(c, _mm256_loadu_ps(p + 24), d3);
    }
    _mm256_store_ps(dot, d0), _mm256_store_ps(dot + 8, d1), _mm256_store_ps(dot + 16, d2),
        _mm256_store_ps(dot + 24, d3);
    __m256i a[4] = {}, q[4] = {};
    for (const TemplateRun& r : v.runs) {
      const int32_t* pa = &img.sum[size_t(y + r.dy) * ps + x0 + b0];
      const int32_t* pb = &img.sq[size_t(y + r.dy) * ps + x0 + b0];
      for (int j = 0; j < 4; ++j) {
        const __m256i ha = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pa + r.x1 + 8 * j));
        const __m256i la = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pa + r.x0 + 8 * j));
        const __m256i hb = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pb + r.x1 + 8 * j));
        const __m256i lb = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pb + r.x0 + 8 * j));
        a[j] = _mm256_add_epi32(a[j], _mm256_sub_epi32(ha, la));
        q[j] = _mm256_add_epi32(q[j], _mm256_sub_epi32(hb, lb));
      }
    }
    for (int j = 0; j < 4; ++j) {
      _mm256_store_si256(reinterpret_cast<__m256i*>(s1 + 8 * j), a[j]);
      _mm256_store_si256(reinterpret_cast<__m256i*>(s2 + 8 * j), q[j]);
    }
    const int m = std::min(32, n - b0);
    if (m == 32) {
      finish_avx2(v, cvar_sqrt, dot, s1, s2, out + b0);
    } else {
      for (int i = 0; i < m; ++i) out[b0 + i] = finish(v, cvar_sqrt, dot[i], s1[i], s2[i]);
    }
  }
}
#endif

using ScanRowFn = void (*)(const ScanImage&, const TemplateVariant&, int, int, int, float*);
ScanRowFn scan_row() {
#if defined(__x86_64__)
  static const ScanRowFn fn =  // a fact about the CPU, fixed at first use
      use_avx2_fma() ? scan_row_avx2 : scan_row_portable;
  return fn;
#else
  return scan_row_portable;
#endif
}
}  // namespace

void scan_placements(const ScanImage& img, const TemplateVariant& v, int x0, int x1, int y0, int y1, float* out) {
  const int nx = x1 - x0 + 1;
  const ScanRowFn fn = scan_row();
  for (int y = y0; y <= y1; ++y) fn(img, v, x0, nx, y, out + size_t(y - y0) * nx);
}

}  // namespace multiscope::match
