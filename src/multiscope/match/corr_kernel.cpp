#include "multiscope/match/corr_kernel.h"

#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define MULTISCOPE_X86 1
#endif

namespace multiscope::match {

CorrSums corr_sums_scalar(const int16_t* coef, const int16_t* mask, int stride, int rows, const uint8_t* img,
                          std::ptrdiff_t img_stride) {
  CorrSums s;
  for (int y = 0; y < rows; ++y) {
    const int16_t* c = coef + std::ptrdiff_t(y) * stride;
    const int16_t* m = mask + std::ptrdiff_t(y) * stride;
    const uint8_t* p = img + y * img_stride;
    for (int x = 0; x < stride; ++x) {
      const int v = p[x];
      s.dot += int64_t(c[x]) * v;
      if (m[x]) {
        s.sum += v;
        s.sum_sq += int64_t(v) * v;
      }
    }
  }
  return s;
}

#ifdef MULTISCOPE_X86
namespace {
// Rows per block between widening the int32 lane sums to int64: with
// |coef| <= kMaxCoef, 16 rows of up to 4096 pixels cannot overflow a lane.
constexpr int kRowBlock = 16;

inline int64_t hsum_epi32_sse(__m128i v) {
  alignas(16) int32_t t[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(t), v);
  return int64_t(t[0]) + t[1] + t[2] + t[3];
}

__attribute__((target("avx2"))) inline int64_t hsum(__m256i v) {
  const __m128i lo = _mm256_castsi256_si128(v), hi = _mm256_extracti128_si256(v, 1);
  return hsum_epi32_sse(_mm_add_epi32(lo, hi));
}
}  // namespace

CorrSums corr_sums_sse2(const int16_t* coef, const int16_t* mask, int stride, int rows, const uint8_t* img,
                        std::ptrdiff_t img_stride) {
  CorrSums s;
  const __m128i zero = _mm_setzero_si128();
  const __m128i ones = _mm_set1_epi16(1);
  for (int y0 = 0; y0 < rows; y0 += kRowBlock) {
    const int y1 = y0 + kRowBlock < rows ? y0 + kRowBlock : rows;
    __m128i ad = zero, a1 = zero, a2 = zero;
    for (int y = y0; y < y1; ++y) {
      const int16_t* c = coef + std::ptrdiff_t(y) * stride;
      const int16_t* m = mask + std::ptrdiff_t(y) * stride;
      const uint8_t* p = img + y * img_stride;
      for (int x = 0; x < stride; x += 8) {
        const __m128i v = _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + x)), zero);
        const __m128i cv = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + x));
        const __m128i vm = _mm_and_si128(v, _mm_loadu_si128(reinterpret_cast<const __m128i*>(m + x)));
        ad = _mm_add_epi32(ad, _mm_madd_epi16(cv, v));
        a1 = _mm_add_epi32(a1, _mm_madd_epi16(vm, ones));
        a2 = _mm_add_epi32(a2, _mm_madd_epi16(vm, v));
      }
    }
    s.dot += hsum_epi32_sse(ad);
    s.sum += hsum_epi32_sse(a1);
    s.sum_sq += hsum_epi32_sse(a2);
  }
  return s;
}

__attribute__((target("avx2"))) CorrSums corr_sums_avx2(const int16_t* coef, const int16_t* mask, int stride, int rows,
                                                        const uint8_t* img, std::ptrdiff_t img_stride) {
  CorrSums s;
  const __m256i zero = _mm256_setzero_si256();
  const __m256i ones = _mm256_set1_epi16(1);
  for (int y0 = 0; y0 < rows; y0 += kRowBlock) {
    const int y1 = y0 + kRowBlock < rows ? y0 + kRowBlock : rows;
    __m256i ad = zero, a1 = zero, a2 = zero;
    for (int y = y0; y < y1; ++y) {
      const int16_t* c = coef + std::ptrdiff_t(y) * stride;
      const int16_t* m = mask + std::ptrdiff_t(y) * stride;
      const uint8_t* p = img + y * img_stride;
      for (int x = 0; x < stride; x += 16) {
        const __m256i v = _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + x)));
        const __m256i cv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(c + x));
        const __m256i vm = _mm256_and_si256(v, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(m + x)));
        ad = _mm256_add_epi32(ad, _mm256_madd_epi16(cv, v));
        a1 = _mm256_add_epi32(a1, _mm256_madd_epi16(vm, ones));
        a2 = _mm256_add_epi32(a2, _mm256_madd_epi16(vm, v));
      }
    }
    s.dot += hsum(ad);
    s.sum += hsum(a1);
    s.sum_sq += hsum(a2);
  }
  return s;
}

bool cpu_has_avx2() { return __builtin_cpu_supports("avx2"); }
bool use_avx2_fma() {
  static const bool ok = [] {  // a fact about the CPU and the environment, fixed at first use
    const char* force = std::getenv("MULTISCOPE_SIMD");
    if (force && (std::strcmp(force, "sse2") == 0 || std::strcmp(force, "scalar") == 0)) return false;
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return ok;
}
#else
CorrSums corr_sums_sse2(const int16_t* coef, const int16_t* mask, int stride, int rows, const uint8_t* img,
                        std::ptrdiff_t img_stride) {
  return corr_sums_scalar(coef, mask, stride, rows, img, img_stride);
}
CorrSums corr_sums_avx2(const int16_t* coef, const int16_t* mask, int stride, int rows, const uint8_t* img,
                        std::ptrdiff_t img_stride) {
  return corr_sums_scalar(coef, mask, stride, rows, img, img_stride);
}
bool cpu_has_avx2() { return false; }
bool use_avx2_fma() { return false; }
#endif

namespace {
struct Choice {
  CorrSumsFn fn;
  const char* name;
};
Choice choose() {
  const char* force = std::getenv("MULTISCOPE_SIMD");
  if (force && std::strcmp(force, "scalar") == 0) return {corr_sums_scalar, "scalar"};
#ifdef MULTISCOPE_X86
  if (force && std::strcmp(force, "sse2") == 0) return {corr_sums_sse2, "sse2"};
  if (use_avx2_fma()) return {corr_sums_avx2, "avx2"};
  return {corr_sums_sse2, "sse2"};
#else
  return {corr_sums_scalar, "scalar"};
#endif
}
const Choice& choice() {
  static const Choice c = choose();  // immutable after first use: a fact about the CPU
  return c;
}
}  // namespace

CorrSumsFn best_corr_sums() { return choice().fn; }
const char* best_corr_sums_name() { return choice().name; }

}  // namespace multiscope::match
