#include "multiscope/match/pose_refiner.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "multiscope/match/avx2_sum.h"
#include "multiscope/match/corr_kernel.h"
#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace multiscope::match {

namespace {
constexpr double kPi = 3.14159265358979323846;
// A step below this (px, at the model's rim for turns) ends the iteration:
// Gauss-Newton converges quadratically, so the error left is far smaller.
constexpr double kConverged_px = 1e-3;
// Steps after which a pose under RefineMotion::give_up_r is given up: the
// first step brings a prediction from the level above (a pixel and a step
// off at most) to its peak, the second settles it.
constexpr int kGiveUpAfterSteps = 2;

struct RowSums {
  float m_v, m_vv, t_v, jx_v, jy_v;
};

// One model row of the dense translation step: bilinear samples with shared
// weights, and the five sums the step needs.
RowSums dense_row_portable(const uchar* r0, const uchar* r1, const float* m, const float* t, const float* jx,
                           const float* jy, int w, float w00, float w01, float w10, float w11) {
  float a = 0, b = 0, c = 0, e = 0, f = 0;
#pragma omp simd reduction(+ : a, b, c, e, f)
  for (int x = 0; x < w; ++x) {
    const float v = w00 * float(r0[x]) + w01 * float(r0[x + 1]) + w10 * float(r1[x]) + w11 * float(r1[x + 1]);
    const float mv = m[x] * v;
    a += mv;
    b += mv * v;
    c += t[x] * v;
    e += jx[x] * v;
    f += jy[x] * v;
  }
  return {a, b, c, e, f};
}

#if defined(__x86_64__)
__attribute__((target("avx2,fma"))) inline __m256 load8_u8(const uchar* p) {
  return _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
}

__attribute__((target("avx2,fma"))) RowSums dense_row_avx2(const uchar* r0, const uchar* r1, const float* m,
                                                           const float* t, const float* jx, const float* jy, int w,
                                                           float w00, float w01, float w10, float w11) {
  const __m256 W00 = _mm256_set1_ps(w00), W01 = _mm256_set1_ps(w01), W10 = _mm256_set1_ps(w10),
               W11 = _mm256_set1_ps(w11);
  __m256 A = _mm256_setzero_ps(), B = A, C = A, E = A, F = A;
  int x = 0;
  for (; x + 8 <= w; x += 8) {
    const __m256 v = _mm256_fmadd_ps(
        W00, load8_u8(r0 + x),
        _mm256_fmadd_ps(W01, load8_u8(r0 + x + 1),
                        _mm256_fmadd_ps(W10, load8_u8(r1 + x), _mm256_mul_ps(W11, load8_u8(r1 + x + 1)))));
    const __m256 mv = _mm256_mul_ps(_mm256_loadu_ps(m + x), v);
    A = _mm256_add_ps(A, mv);
    B = _mm256_fmadd_ps(mv, v, B);
    C = _mm256_fmadd_ps(_mm256_loadu_ps(t + x), v, C);
    E = _mm256_fmadd_ps(_mm256_loadu_ps(jx + x), v, E);
    F = _mm256_fmadd_ps(_mm256_loadu_ps(jy + x), v, F);
  }
  if (x == w) return {hsum8(A), hsum8(B), hsum8(C), hsum8(E), hsum8(F)};
  const RowSums tail = dense_row_portable(r0 + x, r1 + x, m + x, t + x, jx + x, jy + x, w - x, w00, w01, w10, w11);
  return {hsum8(A) + tail.m_v, hsum8(B) + tail.m_vv, hsum8(C) + tail.t_v, hsum8(E) + tail.jx_v, hsum8(F) + tail.jy_v};
}
#endif

// The sums one rotated Gauss-Newton step needs over the selected points:
// bilinear image samples v at the warped offsets, and v times 1, v, the model
// value and the three steepest-descent columns.
struct PointSums {
  double si = 0, sii = 0, sti = 0, sjx = 0, sjy = 0, sjt = 0, sjs = 0;
};
struct PointSet {
  const float *dx, *dy, *t, *jx, *jy, *jt, *js;
};

// Every sample must lie inside the image with its right and lower neighbour.
void point_sums_portable(const uchar* base, std::ptrdiff_t step, float tx, float ty, float c, float s,
                         const PointSet& q, std::size_t k0, std::size_t k1, PointSums& out) {
  double si = 0, sii = 0, sti = 0, sjxi = 0, sjyi = 0, sjti = 0, sjsi = 0;
  for (std::size_t k = k0; k < k1; ++k) {
    const float px = tx + c * q.dx[k] + s * q.dy[k];
    const float py = ty - s * q.dx[k] + c * q.dy[k];
    const int x0 = int(px), y0 = int(py);  // inside the image: truncation is floor
    const float fx = px - float(x0), fy = py - float(y0);
    const uchar* r0 = base + y0 * step + x0;
    const uchar* r1 = r0 + step;
    const float top = float(r0[0]) + fx * (float(r0[1]) - float(r0[0]));
    const float bot = float(r1[0]) + fx * (float(r1[1]) - float(r1[0]));
    const float v = top + fy * (bot - top);
    si += v;
    sii += v * v;
    sti += v * q.t[k];
    sjxi += v * q.jx[k];
    sjyi += v * q.jy[k];
    sjti += v * q.jt[k];
    sjsi += v * q.js[k];
  }
  out.si += si, out.sii += sii, out.sti += sti, out.sjx += sjxi, out.sjy += sjyi, out.sjt += sjti, out.sjs += sjsi;
}

#if defined(__x86_64__)
// Eight points at a time with gathers. Each gather reads the 32 bits that
// end at a sample's right neighbour (x0 - 2 .. x0 + 1), so it never reads
// past a row the portable loop reads; the caller guarantees x0 >= 2.
// Lanes sum in float over blocks of 256 points, then into doubles.
__attribute__((target("avx2,fma"))) void point_sums_avx2(const uchar* base, std::ptrdiff_t step, float tx, float ty,
                                                         float c, float s, const PointSet& q, std::size_t n,
                                                         PointSums& out) {
  const __m256 C = _mm256_set1_ps(c), S = _mm256_set1_ps(s), TX = _mm256_set1_ps(tx), TY = _mm256_set1_ps(ty);
  const __m256i STEP = _mm256_set1_epi32(int(step)), TWO = _mm256_set1_epi32(2), FF = _mm256_set1_epi32(0xff);
  const int* b = reinterpret_cast<const int*>(base);
  std::size_t k = 0;
  const std::size_t n8 = n / 8 * 8;
  while (k < n8) {
    __m256 A = _mm256_setzero_ps(), B = A, T = A, X = A, Y = A, R = A, Z = A;
    const std::size_t end = std::min(n8, k + 256);
    for (; k < end; k += 8) {
      const __m256 dx = _mm256_loadu_ps(q.dx + k), dy = _mm256_loadu_ps(q.dy + k);
      const __m256 px = _mm256_fmadd_ps(S, dy, _mm256_fmadd_ps(C, dx, TX));
      const __m256 py = _mm256_fmadd_ps(C, dy, _mm256_fnmadd_ps(S, dx, TY));
      const __m256i x0 = _mm256_cvttps_epi32(px), y0 = _mm256_cvttps_epi32(py);
      const __m256 fx = _mm256_sub_ps(px, _mm256_cvtepi32_ps(x0)), fy = _mm256_sub_ps(py, _mm256_cvtepi32_ps(y0));
      const __m256i i0 = _mm256_sub_epi32(_mm256_add_epi32(_mm256_mullo_epi32(y0, STEP), x0), TWO);
      const __m256i g0 = _mm256_i32gather_epi32(b, i0, 1);
      const __m256i g1 = _mm256_i32gather_epi32(b, _mm256_add_epi32(i0, STEP), 1);
      const __m256 a0 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(g0, 16), FF));
      const __m256 a1 = _mm256_cvtepi32_ps(_mm256_srli_epi32(g0, 24));
      const __m256 b0 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(g1, 16), FF));
      const __m256 b1 = _mm256_cvtepi32_ps(_mm256_srli_epi32(g1, 24));
      const __m256 top = _mm256_fmadd_ps(fx, _mm256_sub_ps(a1, a0), a0);
      const __m256 bot = _mm256_fmadd_ps(fx, _mm256_sub_ps(b1, b0), b0);
      const __m256 v = _mm256_fmadd_ps(fy, _mm256_sub_ps(bot, top), top);
      A = _mm256_add_ps(A, v);
      B = _mm256_fmadd_ps(v, v, B);
      T = _mm256_fmadd_ps(v, _mm256_loadu_ps(q.t + k), T);
      X = _mm256_fmadd_ps(v, _mm256_loadu_ps(q.jx + k), X);
      Y = _mm256_fmadd_ps(v, _mm256_loadu_ps(q.jy + k), Y);
      R = _mm256_fmadd_ps(v, _mm256_loadu_ps(q.jt + k), R);
      Z = _mm256_fmadd_ps(v, _mm256_loadu_ps(q.js + k), Z);
    }
    out.si += hsum8(A), out.sii += hsum8(B), out.sti += hsum8(T);
    out.sjx += hsum8(X), out.sjy += hsum8(Y), out.sjt += hsum8(R), out.sjs += hsum8(Z);
  }
  point_sums_portable(base, step, tx, ty, c, s, q, n8, n, out);
}
#endif

// The inverse of h4's rows and columns of x, y and (when asked) the turn and
// the scale, in place, zeros elsewhere; all zero when that part is singular.
cv::Matx44d sub_inverse(const cv::Matx44d& h4, bool angle, bool scale) {
  std::vector<int> idx{0, 1};
  if (angle) idx.push_back(2);
  if (scale) idx.push_back(3);
  const int n = int(idx.size());
  cv::Mat h(n, n, CV_64F);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) h.at<double>(a, b) = h4(idx[size_t(a)], idx[size_t(b)]);
  cv::Matx44d out = cv::Matx44d::zeros();
  if (!(std::abs(cv::determinant(h)) > 1e-12)) return out;
  const cv::Mat inv = h.inv();
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) out(idx[size_t(a)], idx[size_t(b)]) = inv.at<double>(a, b);
  return out;
}

using DenseRowFn = RowSums (*)(const uchar*, const uchar*, const float*, const float*, const float*, const float*, int,
                               float, float, float, float);
DenseRowFn dense_row() {
#if defined(__x86_64__)
  static const DenseRowFn fn =  // a fact about the CPU, fixed at first use
      use_avx2_fma() ? dense_row_avx2 : dense_row_portable;
  return fn;
#else
  return dense_row_portable;
#endif
}
}  // namespace

PoseRefiner::PoseRefiner(const cv::Mat& values32f, const cv::Mat& mask8, double cx, double cy, int max_points) {
  CV_Assert(values32f.type() == CV_32FC1 && mask8.type() == CV_8UC1);
  struct Cand {
    int x, y;
    float gx, gy, g2;
  };
  std::vector<Cand> cands;
  const int w = values32f.cols, h = values32f.rows;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      bool ok = true;
      for (int j = -1; j <= 1 && ok; ++j)
        for (int i = -1; i <= 1 && ok; ++i) ok = mask8.at<uchar>(y + j, x + i) != 0;
      if (!ok) continue;
      // Central differences: the derivative of the same linear interpolant the
      // image side samples.
      const float gx = 0.5f * (values32f.at<float>(y, x + 1) - values32f.at<float>(y, x - 1));
      const float gy = 0.5f * (values32f.at<float>(y + 1, x) - values32f.at<float>(y - 1, x));
      cands.push_back({x, y, gx, gy, gx * gx + gy * gy});
    }
  // The dense form, over every interior model pixel.
  {
    Dense& d = dense_;
    d.w = w, d.h = h, d.cx = cx, d.cy = cy;
    const size_t np = size_t(w) * h;
    d.m.assign(np, 0.f), d.t.assign(np, 0.f), d.jx.assign(np, 0.f), d.jy.assign(np, 0.f);
    cv::Matx22d hd = cv::Matx22d::zeros();
    double ts = 0;
    for (const Cand& c : cands) {
      const size_t k = size_t(c.y) * w + c.x;
      const float t = values32f.at<float>(c.y, c.x);
      d.m[k] = 1.f, d.t[k] = t, d.jx[k] = c.gx, d.jy[k] = c.gy;
      d.n += 1, ts += t;
      d.sum_jx += c.gx, d.sum_jy += c.gy, d.sum_jxt += double(c.gx) * t, d.sum_jyt += double(c.gy) * t;
      hd(0, 0) += double(c.gx) * c.gx, hd(0, 1) += double(c.gx) * c.gy, hd(1, 1) += double(c.gy) * c.gy;
    }
    hd(1, 0) = hd(0, 1);
    d.t_mean = d.n > 0 ? ts / d.n : 0;
    d.h_inv = std::abs(cv::determinant(hd)) > 1e-12 ? hd.inv() : cv::Matx22d::zeros();
  }
  // The sparse form: the highest-gradient pixels.
  if (int(cands.size()) > max_points) {
    std::nth_element(cands.begin(), cands.begin() + max_points, cands.end(),
                     [](const Cand& a, const Cand& b) { return a.g2 > b.g2; });
    cands.resize(max_points);
  }
  cv::Matx44d h4 = cv::Matx44d::zeros();
  double tsum = 0;
  for (const Cand& c : cands) {
    const double dx = c.x - cx, dy = c.y - cy;
    // d W / d theta at theta = 0 for W = R(theta) d: (dy, -dx); d W / d ln s
    // at s = 1 for W = s d: (dx, dy).
    const double jt = c.gx * dy - c.gy * dx, js = c.gx * dx + c.gy * dy;
    const double j[4] = {c.gx, c.gy, jt, js};
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) h4(a, b) += j[a] * j[b];
    dx_.push_back(float(dx));
    dy_.push_back(float(dy));
    t_.push_back(values32f.at<float>(c.y, c.x));
    jx_.push_back(c.gx);
    jy_.push_back(c.gy);
    jt_.push_back(float(jt));
    js_.push_back(float(js));
    tsum += values32f.at<float>(c.y, c.x);
  }
  t_mean_ = cands.empty() ? 0 : tsum / double(cands.size());
  t_var_ = 0;
  for (const float t : t_) t_var_ += (double(t) - t_mean_) * (double(t) - t_mean_);
  reach_ = 0;
  for (std::size_t k = 0; k < dx_.size(); ++k) {
    reach_ = std::max(reach_, std::hypot(double(dx_[k]), double(dy_[k])) + 1.0);
    dx_min_ = std::min(dx_min_, double(dx_[k])), dx_max_ = std::max(dx_max_, double(dx_[k]));
    dy_min_ = std::min(dy_min_, double(dy_[k])), dy_max_ = std::max(dy_max_, double(dy_[k]));
    const double j[4] = {jx_[k], jy_[k], jt_[k], js_[k]};
    for (int a = 0; a < 4; ++a) sum_j_[a] += j[a], sum_jt_[a] += j[a] * t_[k];
  }
  for (int set = 0; set < 4; ++set) h_inv_[set] = sub_inverse(h4, set & 1, set & 2);
}

std::optional<Pose> PoseRefiner::refine(const cv::Mat& img8, const Pose& start, const RefineMotion& mo,
                                        bool* gave_up) const {
  if (gave_up) *gave_up = false;
  if (!mo.angle && !mo.scale && start.angle_deg == 0.0 && start.scale == 1.0)
    return refine_translation(img8, start, mo.max_shift_px);
  const std::size_t n = dx_.size();
  const cv::Matx44d& h_inv = h_inv_[(mo.angle ? 1 : 0) + (mo.scale ? 2 : 0)];
  if (n < 8 || h_inv(0, 0) == 0) return std::nullopt;
  double tx = start.x, ty = start.y, th = start.angle_deg * kPi / 180.0, sc = start.scale;
  const int w = img8.cols, h = img8.rows;
  const std::ptrdiff_t step = std::ptrdiff_t(img8.step[0]);
  const uchar* base = img8.data;
  const double dn = double(n);
  const PointSet points{dx_.data(), dy_.data(), t_.data(), jx_.data(), jy_.data(), jt_.data(), js_.data()};
#if defined(__x86_64__)
  const bool avx2 = use_avx2_fma();
#endif
  double last_step = 1e9;
  for (int it = 0; it < 20; ++it) {
    // The scale rides on the rotation's entries: the kernels warp s R d.
    const float c = float(sc * std::cos(th)), s = float(sc * std::sin(th));
    // The whole point set must stay inside the image (one check, not n):
    // the corners of the selected points' box, turned, bound the samples.
    double ex = 0, ey = 0;
    for (double u : {dx_min_, dx_max_})
      for (double v : {dy_min_, dy_max_}) {
        ex = std::max(ex, std::abs(c * u + s * v));
        ey = std::max(ey, std::abs(-s * u + c * v));
      }
    if (tx - ex < 0 || ty - ey < 0 || tx + ex + 1 >= w || ty + ey + 1 >= h) return std::nullopt;
    // Sample the image at the warped model pixels (bilinear) and gather the
    // sums the gain/offset fit and the Gauss-Newton step need in one pass:
    // b = sum J (alpha I + beta - T) = alpha sum J I + beta sum J - sum J T.
    PointSums ps;
#if defined(__x86_64__)
    if (avx2 && tx - ex >= 2)
      point_sums_avx2(base, step, float(tx), float(ty), c, s, points, n, ps);
    else
#endif
      point_sums_portable(base, step, float(tx), float(ty), c, s, points, 0, n, ps);
    const double mi = ps.si / dn, vi = ps.sii - ps.si * mi;
    if (vi <= 1e-9 * dn) return std::nullopt;
    if (it >= kGiveUpAfterSteps && (ps.sti - mi * t_mean_ * dn) < mo.give_up_r * std::sqrt(vi * t_var_)) {
      if (gave_up) *gave_up = true;
      return std::nullopt;
    }
    // Least-squares gain and offset mapping the image samples onto the model.
    const double alpha = (ps.sti - mi * t_mean_ * dn) / vi, beta = t_mean_ - alpha * mi;
    const double sji[4] = {ps.sjx, ps.sjy, ps.sjt, ps.sjs};
    cv::Vec4d b;
    for (int a = 0; a < 4; ++a) b[a] = alpha * sji[a] + beta * sum_j_[a] - sum_jt_[a];
    const cv::Vec4d d = h_inv * b;  // zero in the rows of what does not move
    // W <- W o W(delta)^-1: theta -= dtheta, s /= e^dlns, t -= s R(theta) dt.
    th -= d[2];
    sc *= std::exp(-d[3]);
    const double c2 = sc * std::cos(th), s2 = sc * std::sin(th);
    tx -= c2 * d[0] + s2 * d[1];
    ty -= -s2 * d[0] + c2 * d[1];
    if (std::hypot(tx - start.x, ty - start.y) > mo.max_shift_px ||
        std::abs(th * 180.0 / kPi - start.angle_deg) > mo.max_turn_deg + 1e-12 ||
        std::abs(std::log(sc / start.scale)) > mo.max_log_scale + 1e-12)
      return std::nullopt;
    // Step size in px at the model's rim.
    last_step = sc * (std::hypot(d[0], d[1]) + (std::abs(d[2]) + std::abs(d[3])) * reach_);
    if (last_step < kConverged_px) break;
  }
  // Noise can leave a tiny limit cycle; a step that small is converged enough.
  if (last_step > 1e-2) return std::nullopt;
  return Pose{tx, ty, th * 180.0 / kPi, sc};
}

std::optional<Pose> PoseRefiner::refine_translation(const cv::Mat& img8, const Pose& start, double max_shift_px) const {
  const Dense& d = dense_;
  if (d.n < 8 || d.h_inv(0, 0) == 0) return std::nullopt;
  double tx = start.x, ty = start.y, last_step = 1e9;
  const DenseRowFn row_fn = dense_row();
  const std::ptrdiff_t step = std::ptrdiff_t(img8.step[0]);
  for (int it = 0; it < 20; ++it) {
    // Model pixel (x, y) lands on image (tx - cx + x, ty - cy + y): one
    // integer offset and one fractional part for all pixels.
    const double ox = tx - d.cx, oy = ty - d.cy;
    const int x0 = int(std::floor(ox)), y0 = int(std::floor(oy));
    if (x0 < 0 || y0 < 0 || x0 + d.w + 1 > img8.cols || y0 + d.h + 1 > img8.rows) return std::nullopt;
    const float fx = float(ox - x0), fy = float(oy - y0);
    const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
    double si = 0, sii = 0, sti = 0, sjxi = 0, sjyi = 0;
    for (int y = 0; y < d.h; ++y) {
      const uchar* r0 = img8.data + (y0 + y) * step + x0;
      const uchar* r1 = r0 + step;
      const size_t k0 = size_t(y) * d.w;
      const RowSums rs = row_fn(r0, r1, &d.m[k0], &d.t[k0], &d.jx[k0], &d.jy[k0], d.w, w00, w01, w10, w11);
      si += rs.m_v, sii += rs.m_vv, sti += rs.t_v, sjxi += rs.jx_v, sjyi += rs.jy_v;
    }
    const double mi = si / d.n, vi = sii - si * mi;
    if (vi <= 1e-9 * d.n) return std::nullopt;
    const double alpha = (sti - mi * d.t_mean * d.n) / vi, beta = d.t_mean - alpha * mi;
    const double b0 = alpha * sjxi + beta * d.sum_jx - d.sum_jxt;
    const double b1 = alpha * sjyi + beta * d.sum_jy - d.sum_jyt;
    const cv::Vec2d dd = d.h_inv * cv::Vec2d(b0, b1);
    tx -= dd[0], ty -= dd[1];
    if (std::hypot(tx - start.x, ty - start.y) > max_shift_px) return std::nullopt;
    last_step = std::hypot(dd[0], dd[1]);
    if (last_step < kConverged_px) break;
  }
  if (last_step > 1e-2) return std::nullopt;
  return Pose{tx, ty, 0.0, 1.0};
}

}  // namespace multiscope::match
