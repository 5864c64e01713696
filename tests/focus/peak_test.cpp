// Peak interpolation between samples: exact on a sampled Gaussian, kept
// between the best sample's neighbours, and the best sample itself at either
// end of the samples.
#include "multiscope/focus/peak.h"

#include <gtest/gtest.h>

#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::focus {
namespace {

std::vector<double> gaussian(const std::vector<double>& x, double centre, double sigma, double floor = 0) {
  std::vector<double> s;
  for (double v : x) s.push_back(floor + 100 * std::exp(-(v - centre) * (v - centre) / (2 * sigma * sigma)));
  return s;
}

TEST(FocusPeak, AGaussianIsInterpolatedExactly) {
  const std::vector<double> x = {0, 1, 2, 3, 4, 5};
  for (double c : {1.2, 2.0, 2.37, 3.9}) {
    const Peak p = interpolate_peak(x, gaussian(x, c, 1.3));
    EXPECT_TRUE(p.bracketed);
    EXPECT_NEAR(p.position, c, 1e-9);
  }
  // Unequal spacing, as a search samples.
  const std::vector<double> z = {-400, 0, 60, 400};
  EXPECT_NEAR(interpolate_peak(z, gaussian(z, 31.5, 90)).position, 31.5, 1e-6);
}

TEST(FocusPeak, AtAnEndTheBestSampleIsThePeak) {
  const std::vector<double> x = {0, 1, 2, 3};
  const Peak first = interpolate_peak(x, {9, 5, 3, 1}), last = interpolate_peak(x, {1, 3, 5, 9});
  EXPECT_FALSE(first.bracketed);
  EXPECT_EQ(first.index, 0);
  EXPECT_EQ(first.position, 0);
  EXPECT_EQ(last.index, 3);
  EXPECT_EQ(last.position, 3);
  EXPECT_EQ(interpolate_peak({7}, {1}).position, 7);
}

TEST(FocusPeak, ANoisyPeakStaysBetweenItsNeighbours) {
  const std::vector<double> x = {0, 1, 2};
  const Peak p = interpolate_peak(x, {1.0, 10.0, 9.99});  // nearly flat on one side
  EXPECT_GE(p.position, 0);
  EXPECT_LE(p.position, 2);
  EXPECT_GT(p.position, 1);
  // Zero or negative samples: a parabola through the values themselves.
  EXPECT_NEAR(interpolate_peak(x, {0, 4, 2}).position, 1 + 0.5 * (0 - 2) / (0 - 2 * 4 + 2), 1e-12);
}

TEST(FocusPeak, BadSamplesAreInputErrors) {
  EXPECT_THROW(interpolate_peak({}, {}), InputError);
  EXPECT_THROW(interpolate_peak({0, 1}, {1}), InputError);
  EXPECT_THROW(interpolate_peak({0, 0}, {1, 2}), InputError);
  EXPECT_THROW(interpolate_peak({1, 0}, {1, 2}), InputError);
}

TEST(FocusPeak, LeastSquaresGaussianFindsCentreWidthAndHeight) {
  const std::vector<double> z = {240, 265, 290, 300, 315, 340, 360};
  const LogParabola g = fit_log_parabola(z, gaussian(z, 303.25, 95));
  ASSERT_TRUE(g.ok);
  EXPECT_NEAR(g.vertex, 303.25, 1e-6);
  EXPECT_NEAR(g.width, 95, 1e-6);
  EXPECT_NEAR(g.peak, 100, 1e-6);
  EXPECT_FALSE(fit_log_parabola({0, 1}, {1, 2}).ok);        // two points
  EXPECT_FALSE(fit_log_parabola({0, 1, 2}, {1, 2, 8}).ok);  // no maximum (convex in log)
  EXPECT_FALSE(fit_log_parabola({0, 1, 2}, {1, 0, 1}).ok);  // not all positive
}

}  // namespace
}  // namespace multiscope::focus
