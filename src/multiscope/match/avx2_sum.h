#pragma once
// The sum of a float vector's eight lanes, for the matcher's AVX2 loops
// (internal: include only from translation units that dispatch on
// use_avx2_fma()).
#if defined(__x86_64__)
#include <immintrin.h>

namespace multiscope::match {

__attribute__((target("avx2,fma"))) inline float hsum8(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
  return _mm_cvtss_f32(s);
}

}  // namespace multiscope::match
#endif
