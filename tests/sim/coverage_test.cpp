#include "multiscope/sim/coverage.h"

#include <gtest/gtest.h>

#include <cmath>

namespace multiscope::sim {
namespace {

cv::Mat cover(cv::Rect area, const std::vector<std::vector<cv::Point2d>>& polys) {
  CoverageRaster r;
  r.reset(area);
  for (const auto& p : polys) r.add_polygon(p);
  cv::Mat c;
  r.resolve(c);
  return c;
}

std::vector<cv::Point2d> square(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

TEST(SimCoverage, RectangleCoverageIsItsAreaPerPixel) {
  // Pixel centres at integers: pixel 2 covers [1.5, 2.5).
  const cv::Mat c = cover({0, 0, 6, 4}, {square(1.75, 0.5, 3.5, 2.0)});
  EXPECT_NEAR(c.at<float>(1, 1), 0.0, 1e-6);
  EXPECT_NEAR(c.at<float>(1, 2), 0.75, 1e-6);  // x in [1.75, 2.5)
  EXPECT_NEAR(c.at<float>(1, 3), 1.0, 1e-6);
  EXPECT_NEAR(c.at<float>(2, 3), 0.5, 1e-6);  // y in [1.5, 2.0)
  EXPECT_NEAR(c.at<float>(0, 4), 0.0, 1e-6);
  EXPECT_NEAR(cv::sum(c)[0], 1.75 * 1.5, 1e-5);
}

TEST(SimCoverage, SlantedPolygonsKeepTheirExactArea) {
  // A triangle and a rotated square, either orientation.
  const std::vector<cv::Point2d> tri = {{2.3, 1.1}, {17.8, 4.6}, {6.1, 12.9}};
  std::vector<cv::Point2d> rot;
  for (int i = 0; i < 4; ++i) {
    const double a = 0.3 + i * 3.14159265358979 / 2;
    rot.push_back({30 + 7 * std::cos(a), 10 - 7 * std::sin(a)});
  }
  const double tri_area = 0.5 * std::abs((17.8 - 2.3) * (12.9 - 1.1) - (6.1 - 2.3) * (4.6 - 1.1));
  const cv::Mat c = cover({0, 0, 45, 20}, {tri, rot});
  EXPECT_NEAR(cv::sum(c)[0], tri_area + 2 * 49.0, 1e-3);
  double mn, mx;
  cv::minMaxLoc(c, &mn, &mx);
  EXPECT_GE(mn, 0.0);
  EXPECT_LE(mx, 1.0);
}

TEST(SimCoverage, EdgeMovesMoveTheMassLinearly) {
  // The first moment of the coverage follows a sub-pixel move exactly
  // (area coverage, not supersampling, which would move in steps).
  auto moment = [](double dx) {
    const cv::Mat c = cover({0, 0, 30, 10}, {square(5.2 + dx, 2.0, 20.7 + dx, 7.6)});
    double m = 0, mx = 0;
    for (int y = 0; y < c.rows; ++y)
      for (int x = 0; x < c.cols; ++x) m += c.at<float>(y, x), mx += x * c.at<float>(y, x);
    return std::make_pair(m, mx);
  };
  const auto [m0, mx0] = moment(0);
  for (double dx = 0.01; dx < 0.2; dx += 0.03) {  // both edges stay in their pixels
    const auto [m, mx] = moment(dx);
    EXPECT_NEAR(m, m0, 1e-4);
    // What remains is the measurement's, not the coverage's: a centroid puts
    // an edge pixel's mass at the pixel's centre instead of the covered
    // part's, an error of t (1 - t) / 2 px x its mass per edge (t = the cover).
    auto bias = [](double t) { return t * (1 - t) / 2; };
    const double tl = 0.3 - dx, tr = 0.2 + dx;  // the two edge pixels' cover
    const double predicted = dx + ((bias(tr) - bias(0.2)) - (bias(tl) - bias(0.3))) / 15.5;
    EXPECT_NEAR((mx - mx0) / m0, predicted, 1e-5) << dx;
    EXPECT_NEAR((mx - mx0) / m0, dx, 0.01) << dx;
  }
}

TEST(SimCoverage, ClipsToTheAreaAndAdjacentPolygonsJoinSeamlessly) {
  // A square larger than the area: every pixel fully covered.
  cv::Mat c = cover({10, 10, 5, 5}, {square(0, 0, 100, 100)});
  EXPECT_NEAR(cv::sum(c)[0], 25.0, 1e-5);
  // Two halves sharing an edge inside a pixel, one of them mirrored: no seam.
  c = cover({0, 0, 4, 1}, {square(-0.5, -0.5, 1.3, 0.5), {{1.3, -0.5}, {1.3, 0.5}, {3.5, 0.5}, {3.5, -0.5}}});
  for (int x = 0; x < 4; ++x) EXPECT_NEAR(c.at<float>(0, x), 1.0, 1e-6);
  // An area off to the side of the polygon sees nothing; an empty area is harmless.
  c = cover({50, 0, 5, 5}, {square(0, 0, 10, 10)});
  EXPECT_EQ(cv::countNonZero(c), 0);
  c = cover({0, 0, 0, 0}, {square(0, 0, 10, 10)});
  EXPECT_TRUE(c.empty());
}

}  // namespace
}  // namespace multiscope::sim
