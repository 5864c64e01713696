#pragma once
// One camera view of the rig: how its pixels relate to stage micrometres.
//
// Stage micrometres ("world", _um) are fixed to the optics: a point of the
// stage plate at plate position P is at world P + s when the stage is at s.
// World axes have the image's handedness (x right, y down on screen), and the
// origin is where the rig's reference view (the highest zoom) has its centre.
// Each view keeps one 2x3 affine, pixel = A * world + t, as Micro-Manager keeps
// one pixel-size affine per camera; we keep one per view and use them together.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace multiscope::geometry {

struct ViewGeometry {
  std::string name;
  double zoom = 1.0;  // nominal magnification
  cv::Size size_px{640, 480};
  cv::Matx23d px_from_um = cv::Matx23d(1, 0, 0, 0, 1, 0);

  // A view from its physical parameters: um_per_px, its rotation against the
  // world axes (counter-clockwise on screen, degrees), and center_px, the
  // pixel where the world origin lands.
  static ViewGeometry from_parameters(std::string name, double zoom, cv::Size size_px, double um_per_px,
                                      double rotation_deg, cv::Point2d center_px);

  cv::Point2d to_px(cv::Point2d um) const;
  cv::Point2d to_um(cv::Point2d px) const;
  // Angle of a world direction as seen in this view (and back), degrees ccw.
  double angle_to_view_deg(double world_angle_deg) const { return world_angle_deg + rotation_deg(); }
  double angle_to_world_deg(double view_angle_deg) const { return view_angle_deg - rotation_deg(); }

  double um_per_px() const;     // geometric mean of the two axes' scales
  double rotation_deg() const;  // of the view against the world axes, ccw on screen
  cv::Point2d center_px() const { return {px_from_um(0, 2), px_from_um(1, 2)}; }
  // The field of view in world micrometres: its four corners, clockwise from
  // the image's top-left, and its size.
  std::vector<cv::Point2d> fov_corners_um() const;
  cv::Size2d fov_um() const;

  // True when the pixel point lies inside the image with `margin_px` to spare.
  bool contains(cv::Point2d px, double margin_px = 0) const;
};

// Between views, through world micrometres.
cv::Point2d map_point(const ViewGeometry& from, const ViewGeometry& to, cv::Point2d px);
// A rotated rectangle (cv::RotatedRect's clockwise angle convention) mapped
// from one view to another: centre, size and angle follow the two affines.
cv::RotatedRect map_rotated_rect(const ViewGeometry& from, const ViewGeometry& to, const cv::RotatedRect& r);
// An axis-aligned box mapped to another view: the bounding box of its corners.
cv::Rect2d map_box(const ViewGeometry& from, const ViewGeometry& to, const cv::Rect2d& box);

}  // namespace multiscope::geometry
