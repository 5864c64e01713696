#include "multiscope/focus/measures.h"

#include <algorithm>

#include "multiscope/common/error.h"
#include "multiscope/match/corr_kernel.h"

namespace multiscope::focus {

namespace {

struct Named {
  Measure m;
  const char* name;
};
constexpr Named kNames[] = {
    {Measure::automatic, "auto"},      {Measure::normalized_variance, "normalized_variance"},
    {Measure::tenengrad, "tenengrad"}, {Measure::variance_of_laplacian, "variance_of_laplacian"},
    {Measure::brenner, "brenner"},     {Measure::normalized_tenengrad, "normalized_tenengrad"}};

// What a kernel sums, as bits.
enum Need : unsigned { kMoments = 1, kSobel = 2, kLaplacian = 4, kBrenner = 8 };

unsigned needs(Measure m) {
  switch (resolve(m)) {
    case Measure::normalized_variance:
      return kMoments;
    case Measure::tenengrad:
      return kSobel;
    case Measure::variance_of_laplacian:
      return kLaplacian;
    case Measure::brenner:
      return kBrenner;
    case Measure::normalized_tenengrad:
    case Measure::automatic:
      break;
  }
  return kMoments | kSobel;
}

// The variance of rounding to integers, per pixel.
constexpr double kQuantisationVariance = 1.0 / 12;

// Pixels per block between widening the int32 sums to int64: 512 squared
// Sobel gradients (at most 2 x 1020^2 each) stay below 2^31.
constexpr int kBlockPx = 512;

// sum of a[i] * a[i] + b[i] * b[i] over int16 lanes: the vectoriser makes
// this a multiply-add of pairs (pmaddwd), twice as wide as int32 products.
[[gnu::always_inline]] inline int sum_sq2(const int16_t* a, const int16_t* b, int n) {
  int s = 0;
#pragma omp simd reduction(+ : s)
  for (int i = 0; i < n; ++i) s += a[i] * a[i] + b[i] * b[i];
  return s;
}
[[gnu::always_inline]] inline void sum_and_sq(const int16_t* a, int n, int& s1, int& s2) {
  int u = 0, v = 0;
#pragma omp simd reduction(+ : u, v)
  for (int i = 0; i < n; ++i) u += a[i], v += a[i] * a[i];
  s1 = u, s2 = v;
}

// The sums over rows e.y .. e.y + e.height - 1, columns e.x .. e.x + e.width - 1
// (every pixel's 3x3 neighbourhood inside the image), a block of a row at a
// time: the block's terms in int16 (masked pixels set to 0), then their sums.
// Written for the vectoriser; always inlined into one portable and one AVX2
// function.
template <unsigned kNeed, bool kMasked>
[[gnu::always_inline]] inline void sum_rows(const cv::Mat& img, const cv::Rect& e, const cv::Mat& mask, FocusSums& s) {
  alignas(32) int16_t t1[kBlockPx], t2[kBlockPx], keep_bits[kBlockPx];
  for (int y = e.y; y < e.y + e.height; ++y) {
    const uint8_t* a = img.ptr<uint8_t>(y - 1);
    const uint8_t* b = img.ptr<uint8_t>(y);
    const uint8_t* c = img.ptr<uint8_t>(y + 1);
    const uint8_t* m = kMasked ? mask.ptr<uint8_t>(y) : nullptr;
    for (int x0 = e.x; x0 < e.x + e.width; x0 += kBlockPx) {
      const int len = std::min(kBlockPx, e.x + e.width - x0);
      const uint8_t *A = a + x0, *B = b + x0, *C = c + x0;
      const uint8_t* M = kMasked ? m + x0 : nullptr;
      // A masked-out pixel's terms are and-ed with 0, a counted one's with all ones.
      if constexpr (kMasked) {
        int n = 0;
#pragma omp simd reduction(+ : n)
        for (int i = 0; i < len; ++i) {
          keep_bits[i] = int16_t(-int(M[i] != 0));
          n += M[i] != 0;
        }
        s.n += n;
      } else {
        s.n += len;
      }
      auto keep = [&](int i, int v) -> int16_t {
        if constexpr (kMasked) return int16_t(v & keep_bits[i]);
        return int16_t(v);
      };
      if constexpr (bool(kNeed & kMoments)) {
#pragma omp simd
        for (int i = 0; i < len; ++i) t1[i] = keep(i, B[i]);
        int s1, s2;
        sum_and_sq(t1, len, s1, s2);
        s.sum += s1, s.sum_sq += s2;
      }
      if constexpr (bool(kNeed & kSobel)) {
#pragma omp simd
        for (int i = 0; i < len; ++i) {
          t1[i] = keep(i, (A[i + 1] - A[i - 1]) + 2 * (B[i + 1] - B[i - 1]) + (C[i + 1] - C[i - 1]));
          t2[i] = keep(i, (C[i - 1] + 2 * C[i] + C[i + 1]) - (A[i - 1] + 2 * A[i] + A[i + 1]));
        }
        s.sobel_sq += sum_sq2(t1, t2, len);
      }
      if constexpr (bool(kNeed & kLaplacian)) {
#pragma omp simd
        for (int i = 0; i < len; ++i) t1[i] = keep(i, A[i] + C[i] + B[i - 1] + B[i + 1] - 4 * B[i]);
        int l1, l2;
        sum_and_sq(t1, len, l1, l2);
        s.lap += l1, s.lap_sq += l2;
      }
      if constexpr (bool(kNeed & kBrenner)) {
#pragma omp simd
        for (int i = 0; i < len; ++i) {
          t1[i] = keep(i, B[i + 1] - B[i - 1]);
          t2[i] = keep(i, C[i] - A[i]);
        }
        s.brenner_sq += sum_sq2(t1, t2, len);
      }
    }
  }
}

using SumFn = void (*)(const cv::Mat&, const cv::Rect&, const cv::Mat&, FocusSums&);

template <unsigned kNeed, bool kMasked>
void sum_portable(const cv::Mat& img, const cv::Rect& e, const cv::Mat& mask, FocusSums& s) {
  sum_rows<kNeed, kMasked>(img, e, mask, s);
}

#if defined(__x86_64__) || defined(__i386__)
template <unsigned kNeed, bool kMasked>
__attribute__((target("avx2"))) void sum_avx2(const cv::Mat& img, const cv::Rect& e, const cv::Mat& mask,
                                              FocusSums& s) {
  sum_rows<kNeed, kMasked>(img, e, mask, s);
}
#endif

template <unsigned kNeed, bool kMasked>
SumFn pick() {
#if defined(__x86_64__) || defined(__i386__)
  if (match::use_avx2_fma()) return sum_avx2<kNeed, kMasked>;
#endif
  return sum_portable<kNeed, kMasked>;
}

template <unsigned kNeed>
SumFn pick(bool masked) {
  return masked ? pick<kNeed, true>() : pick<kNeed, false>();
}

SumFn kernel(unsigned need, bool masked) {
  switch (need) {
    case kMoments:
      return pick<kMoments>(masked);
    case kSobel:
      return pick<kSobel>(masked);
    case kLaplacian:
      return pick<kLaplacian>(masked);
    case kBrenner:
      return pick<kBrenner>(masked);
    default:
      break;
  }
  return pick<kMoments | kSobel>(masked);
}

std::string rect_text(const cv::Rect& r) {
  return std::to_string(r.x) + "," + std::to_string(r.y) + "," + std::to_string(r.width) + "," +
         std::to_string(r.height);
}

// The counted rectangle: the region within the image's interior.
cv::Rect counted_rect(const cv::Mat& image, const Region& region) {
  if (image.empty()) throw InputError("focus: empty image");
  if (image.type() != CV_8UC1) throw InputError("focus: the image must be 8-bit grey");
  const cv::Rect whole(0, 0, image.cols, image.rows);
  cv::Rect roi = region.roi.empty() ? whole : region.roi;
  if (region.roi.width < 0 || region.roi.height < 0 || (roi & whole) != roi)
    throw InputError("focus: ROI " + rect_text(region.roi) + " is not inside the " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + " image");
  if (!region.mask.empty() && (region.mask.size() != image.size() || region.mask.type() != CV_8UC1))
    throw InputError("focus: the mask must be 8-bit and the image's size");
  const cv::Rect e = roi & cv::Rect(1, 1, image.cols - 2, image.rows - 2);
  if (e.empty()) throw InputError("focus: the region " + rect_text(roi) + " has no pixel away from the image's border");
  return e;
}

}  // namespace

std::string to_string(Measure m) {
  for (const Named& n : kNames)
    if (n.m == m) return n.name;
  return "auto";
}

Measure measure_from_string(const std::string& name) {
  std::string known;
  for (const Named& n : kNames) {
    if (name == n.name) return n.m;
    known += (known.empty() ? "" : ", ") + std::string(n.name);
  }
  throw InputError("focus: unknown measure '" + name + "' (" + known + ")");
}

const std::vector<Measure>& all_measures() {
  static const std::vector<Measure> all = {Measure::normalized_variance, Measure::tenengrad,
                                           Measure::variance_of_laplacian, Measure::brenner,
                                           Measure::normalized_tenengrad};
  return all;
}

Measure resolve(Measure m) { return m == Measure::automatic ? Measure::normalized_tenengrad : m; }

FocusSums focus_sums(const cv::Mat& image, Measure m, const Region& region) {
  const cv::Rect e = counted_rect(image, region);
  FocusSums s;
  kernel(needs(m), !region.mask.empty())(image, e, region.mask, s);
  if (s.n == 0) throw InputError("focus: the mask selects no pixel of the region " + rect_text(e));
  return s;
}

double measure_from_sums(Measure m, const FocusSums& s) {
  if (s.n <= 0) return 0;
  const double n = double(s.n);
  // The variance exactly: n * sum_sq - sum^2 overflows 64 bits on large images.
  const __int128 nv = __int128(s.n) * s.sum_sq - __int128(s.sum) * s.sum;
  const double variance = double(nv) / (n * n);
  const double mean = double(s.sum) / n;
  switch (resolve(m)) {
    case Measure::normalized_variance:
      return mean > 0 ? variance / mean : 0.0;
    case Measure::tenengrad:
      return double(s.sobel_sq) / n;
    case Measure::variance_of_laplacian: {
      const __int128 nl = __int128(s.n) * s.lap_sq - __int128(s.lap) * s.lap;
      return double(nl) / (n * n);
    }
    case Measure::brenner:
      return double(s.brenner_sq) / n;
    case Measure::normalized_tenengrad:
    case Measure::automatic:
      break;
  }
  // Less the 8-bit quantisation noise, which a darker exposure does not
  // scale down with the image: uniform rounding errors of variance 1/12 add
  // 1/12 to the variance and 2 to Tenengrad (the Sobel pair's squared taps
  // sum to 24). A Sobel gradient is 8 x the slope: / 64 makes this the mean
  // squared frequency, (rad/px)^2, for content well below Nyquist.
  const double signal_var = variance - kQuantisationVariance;
  const double signal_sobel = double(s.sobel_sq) / n - 24 * kQuantisationVariance;
  return signal_var > 0 && signal_sobel > 0 ? signal_sobel / (64.0 * signal_var) : 0.0;
}

double sharpness(const cv::Mat& image, Measure m, const Region& region) {
  return measure_from_sums(m, focus_sums(image, m, region));
}

}  // namespace multiscope::focus
