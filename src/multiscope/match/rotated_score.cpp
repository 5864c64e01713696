#include "multiscope/match/rotated_score.h"

#include <algorithm>
#include <cmath>

#include "multiscope/match/avx2_sum.h"
#include "multiscope/match/corr_kernel.h"
#include "multiscope/match/template_variant.h"
#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace multiscope::match {

namespace {
struct RowSums {
  double t = 0, tt = 0, i = 0, ii = 0, ti = 0, n = 0;
};

// Turns by multiples of 90 degrees put samples exactly on the support's
// edges; a hair of tolerance keeps float rounding from dropping an edge row.
constexpr float kTie = 1e-4f;

// One box row's inputs: pixels [x0, x1] sample the model at (u0 + du x,
// v0 + dv x) with normalised bilinear weights and meet img[x]. r does not
// change when either side is shifted; shifting both near their means keeps
// the float sums from cancelling (an image offset then changes nothing).
struct Row {
  const float *vm, *m;
  int pw, w, h;
  bool full;
  float u0, du, v0, dv;
  int x0, x1;
  const uchar* img;
  float t_shift, p_shift;
};

void score_row_portable(const Row& r, int x0, RowSums& out) {
  float st = 0, stt = 0, si = 0, sii = 0, sti = 0, n = 0;
  const float lo = -0.5f - kTie, hi_u = float(r.w) - 0.5f + kTie, hi_v = float(r.h) - 0.5f + kTie;
  for (int x = x0; x <= r.x1; ++x) {
    const float u = r.u0 + r.du * float(x), v = r.v0 + r.dv * float(x);
    const bool inside = u >= lo && u <= hi_u && v >= lo && v <= hi_v;
    if (!inside) continue;
    const float fu = std::floor(u), fv = std::floor(v);
    const float a = u - fu, b = v - fv;
    // Padded planes: model pixel (j, k) is at (k + 1) * pw + j + 1.
    const int j = std::clamp(int(fu) + 1, 0, r.w), k = std::clamp(int(fv) + 1, 0, r.h);
    const float* m = r.m + k * r.pw + j;
    const float* vm = r.vm + k * r.pw + j;
    const float m0 = m[0] + a * (m[1] - m[0]), m1 = m[r.pw] + a * (m[r.pw + 1] - m[r.pw]);
    const float wm = m0 + b * (m1 - m0);
    if (!r.full && !(wm >= 0.5f - kTie)) continue;
    const float t0 = vm[0] + a * (vm[1] - vm[0]), t1 = vm[r.pw] + a * (vm[r.pw + 1] - vm[r.pw]);
    const float t = (t0 + b * (t1 - t0)) / wm - r.t_shift;
    const float p = float(r.img[x]) - r.p_shift;
    st += t, stt += t * t, si += p, sii += p * p, sti += t * p, n += 1;
  }
  out.t += st, out.tt += stt, out.i += si, out.ii += sii, out.ti += sti, out.n += n;
}

#if defined(__x86_64__)
// plane[q] and plane[q + 1] for eight indices q: half the gathered elements of
// two 32-bit gathers (left and right neighbours are adjacent: one 64-bit
// element each), then put back in lane order.
__attribute__((target("avx2,fma"))) inline void pairs(const float* plane, __m256i q, __m256& left, __m256& right) {
  const double* base = reinterpret_cast<const double*>(plane);
  // The masked form: GCC 12's plain one reads an uninitialised register.
  const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1)), zero = _mm256_setzero_pd();
  const __m256 lo = _mm256_castpd_ps(_mm256_mask_i32gather_pd(zero, base, _mm256_castsi256_si128(q), all, 4));
  const __m256 hi = _mm256_castpd_ps(_mm256_mask_i32gather_pd(zero, base, _mm256_extracti128_si256(q, 1), all, 4));
  // shuffle_ps leaves lanes in the order 0 1 4 5 | 2 3 6 7.
  const __m256 l = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0));
  const __m256 r = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1));
  left = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(l), _MM_SHUFFLE(3, 1, 2, 0)));
  right = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(r), _MM_SHUFFLE(3, 1, 2, 0)));
}

// Eight pixels at a time: the four neighbours of each sample gathered from
// both planes; lanes outside the support are masked to zero.
__attribute__((target("avx2,fma"))) void score_row_avx2(const Row& r, RowSums& out) {
  const __m256 lo = _mm256_set1_ps(-0.5f - kTie), hi_u = _mm256_set1_ps(float(r.w) - 0.5f + kTie),
               hi_v = _mm256_set1_ps(float(r.h) - 0.5f + kTie), half = _mm256_set1_ps(0.5f - kTie);
  const __m256 U0 = _mm256_set1_ps(r.u0), DU = _mm256_set1_ps(r.du), V0 = _mm256_set1_ps(r.v0),
               DV = _mm256_set1_ps(r.dv), TS = _mm256_set1_ps(r.t_shift), PS = _mm256_set1_ps(r.p_shift),
               one = _mm256_set1_ps(1.f), lane = _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i PW = _mm256_set1_epi32(r.pw), ONE = _mm256_set1_epi32(1), ZERO = _mm256_setzero_si256(),
                WMAX = _mm256_set1_epi32(r.w), HMAX = _mm256_set1_epi32(r.h);
  __m256 st = _mm256_setzero_ps(), stt = st, si = st, sii = st, sti = st, sn = st;
  int x = r.x0;
  for (; x + 8 <= r.x1 + 1; x += 8) {
    const __m256 xs = _mm256_add_ps(_mm256_set1_ps(float(x)), lane);
    const __m256 u = _mm256_fmadd_ps(DU, xs, U0), v = _mm256_fmadd_ps(DV, xs, V0);
    __m256 ok = _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(u, lo, _CMP_GE_OQ), _mm256_cmp_ps(u, hi_u, _CMP_LE_OQ)),
                              _mm256_and_ps(_mm256_cmp_ps(v, lo, _CMP_GE_OQ), _mm256_cmp_ps(v, hi_v, _CMP_LE_OQ)));
    if (_mm256_movemask_ps(ok) == 0) continue;
    const __m256 fu = _mm256_floor_ps(u), fv = _mm256_floor_ps(v);
    const __m256 a = _mm256_sub_ps(u, fu), b = _mm256_sub_ps(v, fv);
    const __m256i j = _mm256_min_epi32(_mm256_max_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(fu), ONE), ZERO), WMAX);
    const __m256i k = _mm256_min_epi32(_mm256_max_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(fv), ONE), ZERO), HMAX);
    const __m256i q = _mm256_add_epi32(_mm256_mullo_epi32(k, PW), j), q2 = _mm256_add_epi32(q, PW);
    __m256 m00, m01, m10, m11;
    pairs(r.m, q, m00, m01);
    pairs(r.m, q2, m10, m11);
    const __m256 mt = _mm256_fmadd_ps(a, _mm256_sub_ps(m01, m00), m00);
    const __m256 mb = _mm256_fmadd_ps(a, _mm256_sub_ps(m11, m10), m10);
    const __m256 wm = _mm256_fmadd_ps(b, _mm256_sub_ps(mb, mt), mt);
    if (!r.full) ok = _mm256_and_ps(ok, _mm256_cmp_ps(wm, half, _CMP_GE_OQ));
    __m256 t00, t01, t10, t11;
    pairs(r.vm, q, t00, t01);
    pairs(r.vm, q2, t10, t11);
    const __m256 tt = _mm256_fmadd_ps(a, _mm256_sub_ps(t01, t00), t00);
    const __m256 tb = _mm256_fmadd_ps(a, _mm256_sub_ps(t11, t10), t10);
    const __m256 wv = _mm256_fmadd_ps(b, _mm256_sub_ps(tb, tt), tt);
    // Lanes off the support may divide by zero: the mask clears them.
    const __m256 t = _mm256_and_ps(ok, _mm256_sub_ps(_mm256_div_ps(wv, wm), TS));
    const __m256 px =
        _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(r.img + x))));
    const __m256 p = _mm256_and_ps(ok, _mm256_sub_ps(px, PS));
    st = _mm256_add_ps(st, t);
    stt = _mm256_fmadd_ps(t, t, stt);
    si = _mm256_add_ps(si, p);
    sii = _mm256_fmadd_ps(p, p, sii);
    sti = _mm256_fmadd_ps(t, p, sti);
    sn = _mm256_add_ps(sn, _mm256_and_ps(ok, one));
  }
  out.t += hsum8(st), out.tt += hsum8(stt), out.i += hsum8(si), out.ii += hsum8(sii), out.ti += hsum8(sti);
  out.n += hsum8(sn);
  score_row_portable(r, x, out);
}
#endif

// The bx where lo <= a bx + b <= hi, widened by a pixel: [first, last].
void span(double a, double b, double lo, double hi, double& first, double& last) {
  if (std::abs(a) < 1e-12) {
    if (b < lo - 1 || b > hi + 1) first = 1, last = 0;
    return;
  }
  double p = (lo - b) / a, q = (hi - b) / a;
  if (p > q) std::swap(p, q);
  first = std::max(first, p - 1), last = std::min(last, q + 1);
}
}  // namespace

RotatedScorer::RotatedScorer(const cv::Mat& values32f, const cv::Mat& mask8, double cx, double cy)
    : w_(values32f.cols), h_(values32f.rows), pw_(values32f.cols + 2), cx_(cx), cy_(cy) {
  CV_Assert(values32f.type() == CV_32FC1 && mask8.type() == CV_8UC1 && values32f.size() == mask8.size());
  full_ = cv::countNonZero(mask8) == int(mask8.total());
  t_mean_ = float(cv::mean(values32f, mask8)[0]);
  vm_.assign(size_t(pw_) * (h_ + 2), 0.f);
  m_.assign(vm_.size(), 0.f);
  for (int y = 0; y < h_; ++y)
    for (int x = 0; x < w_; ++x)
      if (mask8.at<uchar>(y, x)) {
        const size_t q = size_t(y + 1) * pw_ + size_t(x + 1);
        vm_[q] = values32f.at<float>(y, x);
        m_[q] = 1.f;
      }
  // Without a mask rotate_model() replicates the border, which equals the
  // normalised weights the zero padding gives here.
}

std::optional<double> RotatedScorer::ncc(double angle_deg, const cv::Mat& img8, double x, double y,
                                         double scale) const {
  CV_Assert(img8.type() == CV_8UC1);
  if (empty()) return std::nullopt;
  const RotationBox rb = rotation_box(w_, h_, cx_, cy_, angle_deg, scale);
  const long ox = std::lround(x - rb.cx), oy = std::lround(y - rb.cy);
  if (ox < 0 || oy < 0 || ox + rb.width > img8.cols || oy + rb.height > img8.rows) return std::nullopt;
  const cv::Matx23d& A = rb.inv;
  const float p_shift = img8.at<uchar>(int(oy) + rb.height / 2, int(ox) + rb.width / 2);
  RowSums sums;
#if defined(__x86_64__)
  const bool avx2 = use_avx2_fma();
#endif
  for (int by = 0; by < rb.height; ++by) {
    const double ub = A(0, 1) * by + A(0, 2), vb = A(1, 1) * by + A(1, 2);
    double first = 0, last = rb.width - 1;
    span(A(0, 0), ub, -0.5, w_ - 0.5, first, last);
    span(A(1, 0), vb, -0.5, h_ - 0.5, first, last);
    const int x0 = std::max(0, int(std::ceil(first))), x1 = std::min(rb.width - 1, int(std::floor(last)));
    if (x0 > x1) continue;
    const Row row{vm_.data(),
                  m_.data(),
                  pw_,
                  w_,
                  h_,
                  full_,
                  float(ub),
                  float(A(0, 0)),
                  float(vb),
                  float(A(1, 0)),
                  x0,
                  x1,
                  img8.ptr<uchar>(int(oy) + by) + ox,
                  t_mean_,
                  p_shift};
#if defined(__x86_64__)
    if (avx2) {
      score_row_avx2(row, sums);
      continue;
    }
#endif
    score_row_portable(row, x0, sums);
  }
  const double t = sums.t, tt = sums.tt, i = sums.i, ii = sums.ii, ti = sums.ti, n = sums.n;
  if (n == 0) return 0.0;
  const double vt = tt - t * t / n, vi = ii - i * i / n;
  if (vt <= 1e-6 * n || vi <= 1e-6 * n) return 0.0;
  return std::clamp((ti - t * i / n) / std::sqrt(vt * vi), -1.0, 1.0);
}

}  // namespace multiscope::match
