#include "multiscope/match/corr_kernel.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace multiscope::match {
namespace {

struct Case {
  int stride, rows, width;
};

// The SIMD kernels must give the scalar reference's sums exactly, including
// large templates (int32 lane overflow) and extreme values.
TEST(CorrKernel, SimdMatchesScalarExactly) {
  std::mt19937 rng(7);
  for (const Case c : {Case{16, 1, 3}, Case{16, 8, 16}, Case{32, 17, 29}, Case{144, 130, 140}, Case{640, 480, 640}}) {
    std::vector<int16_t> coef(size_t(c.stride) * c.rows, 0), mask(coef.size(), 0);
    std::vector<uint8_t> img(size_t(c.stride + 16) * c.rows);
    for (auto& p : img) p = uint8_t(rng() & 255);
    for (int y = 0; y < c.rows; ++y)
      for (int x = 0; x < c.width; ++x) {
        const bool on = (rng() % 5) != 0;
        coef[size_t(y) * c.stride + x] = on ? int16_t(int(rng() % (2 * kMaxCoef + 1)) - kMaxCoef) : 0;
        mask[size_t(y) * c.stride + x] = on ? -1 : 0;
      }
    // Worst case for overflow: every coefficient at the bound on bright pixels.
    if (c.rows == 480) {
      std::fill(coef.begin(), coef.end(), int16_t(kMaxCoef));
      std::fill(mask.begin(), mask.end(), int16_t(-1));
      std::fill(img.begin(), img.end(), uint8_t(255));
    }
    const CorrSums ref = corr_sums_scalar(coef.data(), mask.data(), c.stride, c.rows, img.data(), c.stride + 16);
    const CorrSums sse = corr_sums_sse2(coef.data(), mask.data(), c.stride, c.rows, img.data(), c.stride + 16);
    EXPECT_EQ(ref.dot, sse.dot);
    EXPECT_EQ(ref.sum, sse.sum);
    EXPECT_EQ(ref.sum_sq, sse.sum_sq);
    if (cpu_has_avx2()) {
      const CorrSums avx = corr_sums_avx2(coef.data(), mask.data(), c.stride, c.rows, img.data(), c.stride + 16);
      EXPECT_EQ(ref.dot, avx.dot);
      EXPECT_EQ(ref.sum, avx.sum);
      EXPECT_EQ(ref.sum_sq, avx.sum_sq);
    }
  }
}

TEST(CorrKernel, DispatchNamesAKernel) {
  const std::string name = best_corr_sums_name();
  EXPECT_TRUE(name == "avx2" || name == "sse2" || name == "scalar") << name;
}

}  // namespace
}  // namespace multiscope::match
