#pragma once
// The outlines of the objects the simulator draws, in the object's own
// micrometres (origin at its centre, x along its length / the gripper's
// axis), as layers of polygons painted bottom to top, each with one radiance.
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/sim/scene.h"

namespace multiscope::sim {

using Polygon = std::vector<cv::Point2d>;

struct Layer {
  float radiance = 0;             // grey levels at gain 1, offset 0
  std::vector<Polygon> polygons;  // disjoint, each convex or simple
};

struct ObjectShape {
  std::vector<Layer> layers;
  // Convex pieces whose union is the object's silhouette (body and leads,
  // or the two jaws): what visibility is decided on.
  std::vector<Polygon> silhouette;
  double z_um = 0;     // the height that sets its defocus
  cv::Size2d size_um;  // length x width, as ground truth reports it
};

// The IC of spec: leads, bevelled body, top, marking glyphs, pin-1 dimple.
// The marking and the body shade come from spec.seed.
ObjectShape part_shape(const PartSpec& spec);
ObjectShape gripper_shape(const Gripper& gripper);

// Local um -> world um for an object at `position_um`, turned by angle_deg
// counter-clockwise on screen (y down).
cv::Matx23d world_from_local(cv::Point2d position_um, double angle_deg);
// a then b: (b * a)(x) = b(a(x)).
cv::Matx23d compose(const cv::Matx23d& b, const cv::Matx23d& a);
cv::Point2d apply(const cv::Matx23d& m, cv::Point2d p);

}  // namespace multiscope::sim
