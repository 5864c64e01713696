#pragma once
// The hot loop of the matcher: for one placement of a template variant, the
// three sums that make the normalised correlation of a masked template:
//   dot = sum coef*I, sum = sum_{mask} I, sum_sq = sum_{mask} I^2.
// Templates are int16 rows padded to a multiple of 16 (zeros beyond the
// support); the image is 8-bit. Kernels for AVX2 and SSE2 are chosen at run
// time, so an x86-64 without AVX2 takes the SSE2 path; the scalar kernel is the
// reference the tests compare them with.
#include <cstddef>
#include <cstdint>

namespace multiscope::match {

struct CorrSums {
  int64_t dot = 0;
  int64_t sum = 0;
  int64_t sum_sq = 0;
};

// coef and mask: `rows` rows of `stride` int16 (stride % 16 == 0); mask lanes
// are 0 or -1 (all bits). img: `rows` rows `img_stride` bytes apart, each
// readable for `stride` bytes.
using CorrSumsFn = CorrSums (*)(const int16_t* coef, const int16_t* mask, int stride, int rows, const uint8_t* img,
                                std::ptrdiff_t img_stride);

CorrSums corr_sums_scalar(const int16_t* coef, const int16_t* mask, int stride, int rows, const uint8_t* img,
                          std::ptrdiff_t img_stride);
CorrSums corr_sums_sse2(const int16_t* coef, const int16_t* mask, int stride, int rows, const uint8_t* img,
                        std::ptrdiff_t img_stride);
CorrSums corr_sums_avx2(const int16_t* coef, const int16_t* mask, int stride, int rows, const uint8_t* img,
                        std::ptrdiff_t img_stride);

bool cpu_has_avx2();
// True when the AVX2+FMA kernels may run: the CPU has them and MULTISCOPE_SIMD
// does not force a narrower path (sse2 or scalar, for tests of the portable
// code on any machine). Every dispatcher of the matcher asks this.
bool use_avx2_fma();
// The fastest kernel this CPU runs; set MULTISCOPE_SIMD=sse2 or scalar to force one.
CorrSumsFn best_corr_sums();
const char* best_corr_sums_name();

// Largest |coef| the kernels accept without int32 overflow inside a 16-row block.
constexpr int kMaxCoef = 2047;

}  // namespace multiscope::match
