#include "multiscope/geometry/view_geometry.h"

#include <gtest/gtest.h>

namespace multiscope::geometry {
namespace {

TEST(ViewGeometry, PaperScaleIs69_5PxPer1000Um) {
  const auto v = ViewGeometry::from_parameters("low", 1.0, {640, 480}, 14.39, 0.0, {319.5, 239.5});
  const cv::Point2d a = v.to_px({0, 0}), b = v.to_px({1000, 0});
  EXPECT_NEAR(b.x - a.x, 69.49, 0.01);
  EXPECT_NEAR(v.um_per_px(), 14.39, 1e-12);
  EXPECT_NEAR(v.fov_um().width, 640 * 14.39, 1e-6);
  EXPECT_NEAR(v.fov_um().height, 480 * 14.39, 1e-6);
}

TEST(ViewGeometry, ParametersRoundTrip) {
  const auto v = ViewGeometry::from_parameters("mid", 1.5, {640, 480}, 9.6, 0.7, {321.25, 237.0});
  EXPECT_NEAR(v.um_per_px(), 9.6, 1e-12);
  EXPECT_NEAR(v.rotation_deg(), 0.7, 1e-12);
  EXPECT_NEAR(v.center_px().x, 321.25, 1e-12);
  for (const cv::Point2d p : {cv::Point2d(0, 0), cv::Point2d(-1234.5, 777.25), cv::Point2d(3000, -2000)}) {
    const cv::Point2d q = v.to_um(v.to_px(p));
    EXPECT_NEAR(q.x, p.x, 1e-9);
    EXPECT_NEAR(q.y, p.y, 1e-9);
  }
}

TEST(ViewGeometry, RotationTurnsCounterClockwiseOnScreen) {
  // A view turned +90 degrees sees the world x axis pointing up the screen.
  const auto v = ViewGeometry::from_parameters("r", 1.0, {640, 480}, 1.0, 90.0, {0, 0});
  const cv::Point2d p = v.to_px({10, 0});
  EXPECT_NEAR(p.x, 0, 1e-9);
  EXPECT_NEAR(p.y, -10, 1e-9);
  EXPECT_NEAR(v.angle_to_view_deg(5), 95, 1e-12);
}

TEST(ViewGeometry, ContainsWithMargin) {
  const auto v = ViewGeometry::from_parameters("v", 1.0, {640, 480}, 1.0, 0.0, {319.5, 239.5});
  EXPECT_TRUE(v.contains({0, 0}));
  EXPECT_TRUE(v.contains({639.4, 479.4}));
  EXPECT_FALSE(v.contains({640, 10}));
  EXPECT_FALSE(v.contains({5, 5}, 10));
  EXPECT_TRUE(v.contains({15, 15}, 10));
}

TEST(ViewGeometry, LowToHighAndBackRoundTrips) {
  const auto low = ViewGeometry::from_parameters("low", 1.0, {640, 480}, 14.39, 0.4, {322.7, 237.1});
  const auto high = ViewGeometry::from_parameters("high", 3.0, {640, 480}, 14.39 / 2.996, 0.0, {319.5, 239.5});
  const cv::Point2d p(300.25, 250.5);
  const cv::Point2d h = map_point(low, high, p), back = map_point(high, low, h);
  EXPECT_NEAR(back.x, p.x, 1e-9);
  EXPECT_NEAR(back.y, p.y, 1e-9);
  // Distances scale by the zoom ratio.
  const cv::Point2d q(310.25, 250.5);
  EXPECT_NEAR(cv::norm(map_point(low, high, q) - h), 10 * 2.996, 1e-9);

  const cv::RotatedRect r(cv::Point2f(300, 250), cv::Size2f(40, 80), 30);
  const cv::RotatedRect rh = map_rotated_rect(low, high, r);
  EXPECT_NEAR(rh.size.width, 40 * 2.996, 1e-3);
  EXPECT_NEAR(rh.size.height, 80 * 2.996, 1e-3);
  // The low view is turned +0.4 deg ccw against the world, the high not: the
  // box turns 0.4 deg clockwise (RotatedRect's sense) going high.
  EXPECT_NEAR(rh.angle, 30 + 0.4, 1e-3);
  const cv::RotatedRect rb = map_rotated_rect(high, low, rh);
  EXPECT_NEAR(rb.center.x, 300, 1e-3);
  EXPECT_NEAR(rb.angle, 30, 1e-3);

  const cv::Rect2d b = map_box(low, high, cv::Rect2d(300, 250, 10, 20));
  EXPECT_NEAR(b.width, 2.996 * (10 * std::cos(0.4 * CV_PI / 180) + 20 * std::sin(0.4 * CV_PI / 180)), 1e-6);
}

}  // namespace
}  // namespace multiscope::geometry
