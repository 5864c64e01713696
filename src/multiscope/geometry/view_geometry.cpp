#include "multiscope/geometry/view_geometry.h"

#include <algorithm>
#include <cmath>

namespace multiscope::geometry {

namespace {
constexpr double kPi = 3.14159265358979323846;
cv::Matx22d linear(const cv::Matx23d& m) { return {m(0, 0), m(0, 1), m(1, 0), m(1, 1)}; }
}  // namespace

ViewGeometry ViewGeometry::from_parameters(std::string name, double zoom, cv::Size size_px, double um_per_px,
                                           double rotation_deg, cv::Point2d center_px) {
  ViewGeometry v;
  v.name = std::move(name);
  v.zoom = zoom;
  v.size_px = size_px;
  const double a = rotation_deg * kPi / 180.0, s = 1.0 / um_per_px;
  // getRotationMatrix2D's convention: [cos sin; -sin cos] turns ccw on screen.
  v.px_from_um =
      cv::Matx23d(s * std::cos(a), s * std::sin(a), center_px.x, -s * std::sin(a), s * std::cos(a), center_px.y);
  return v;
}

cv::Point2d ViewGeometry::to_px(cv::Point2d um) const {
  const auto& m = px_from_um;
  return {m(0, 0) * um.x + m(0, 1) * um.y + m(0, 2), m(1, 0) * um.x + m(1, 1) * um.y + m(1, 2)};
}

cv::Point2d ViewGeometry::to_um(cv::Point2d px) const {
  const cv::Matx22d inv = linear(px_from_um).inv();
  const cv::Vec2d d(px.x - px_from_um(0, 2), px.y - px_from_um(1, 2));
  const cv::Vec2d u = inv * d;
  return {u[0], u[1]};
}

double ViewGeometry::um_per_px() const { return 1.0 / std::sqrt(std::abs(cv::determinant(linear(px_from_um)))); }

double ViewGeometry::rotation_deg() const {
  // The image of the world x axis is (cos a, -sin a) scaled.
  return std::atan2(-px_from_um(1, 0), px_from_um(0, 0)) * 180.0 / kPi;
}

std::vector<cv::Point2d> ViewGeometry::fov_corners_um() const {
  const double w = size_px.width - 0.5, h = size_px.height - 0.5;
  return {to_um({-0.5, -0.5}), to_um({w, -0.5}), to_um({w, h}), to_um({-0.5, h})};
}

cv::Size2d ViewGeometry::fov_um() const {
  const auto c = fov_corners_um();
  return {cv::norm(c[1] - c[0]), cv::norm(c[3] - c[0])};
}

bool ViewGeometry::contains(cv::Point2d px, double margin_px) const {
  return px.x >= -0.5 + margin_px && px.y >= -0.5 + margin_px && px.x <= size_px.width - 0.5 - margin_px &&
         px.y <= size_px.height - 0.5 - margin_px;
}

cv::Point2d map_point(const ViewGeometry& from, const ViewGeometry& to, cv::Point2d px) {
  return to.to_px(from.to_um(px));
}

cv::RotatedRect map_rotated_rect(const ViewGeometry& from, const ViewGeometry& to, const cv::RotatedRect& r) {
  // Map the centre and two half-axis vectors; the result is exact for
  // similarity transforms (the rig's views) and the best rectangle otherwise.
  cv::Point2f pts[4];
  r.points(pts);  // bottomLeft, topLeft, topRight, bottomRight
  const cv::Point2d c = map_point(from, to, r.center);
  const cv::Point2d p0 = map_point(from, to, pts[0]), p1 = map_point(from, to, pts[1]),
                    p2 = map_point(from, to, pts[2]);
  const cv::Point2d hvec = p1 - p0, wvec = p2 - p1;               // height side, width side
  const double angle = std::atan2(wvec.y, wvec.x) * 180.0 / kPi;  // clockwise on screen, as RotatedRect
  return cv::RotatedRect(cv::Point2f(float(c.x), float(c.y)), cv::Size2f(float(cv::norm(wvec)), float(cv::norm(hvec))),
                         float(angle));
}

cv::Rect2d map_box(const ViewGeometry& from, const ViewGeometry& to, const cv::Rect2d& b) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const cv::Point2d p : {b.tl(), cv::Point2d(b.x + b.width, b.y), b.br(), cv::Point2d(b.x, b.y + b.height)}) {
    const cv::Point2d q = map_point(from, to, p);
    x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x), y1 = std::max(y1, q.y);
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

}  // namespace multiscope::geometry
