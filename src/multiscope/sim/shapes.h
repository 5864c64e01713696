#pragma once
// The outlines of the objects the simulator draws, in the object's own
// micrometres (origin at its centre, x along its length / the gripper's
// axis), as layers of polygons painted bottom to top, each with one radiance
// and on one of the object's surfaces (a height, which sets its defocus).
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "multiscope/sim/scene.h"

namespace multiscope::sim {

using Polygon = std::vector<cv::Point2d>;

struct Layer {
  float radiance = 0;             // grey levels at gain 1, offset 0
  std::vector<Polygon> polygons;  // disjoint, each convex or simple
  int surface = 0;                // index into ObjectShape::surfaces
};

// A face of the object at one height: the IC's top (and the marking and
// rim on it), its leads; the gripper's jaws.
struct Surface {
  std::string name;
  double z_um = 0;  // above the object's base (a part: its underside; the gripper: its z)
};

struct ObjectShape {
  std::vector<Layer> layers;
  std::vector<Surface> surfaces;
  // Convex pieces whose union is the object's silhouette (body and leads,
  // or the two jaws): what visibility is decided on.
  std::vector<Polygon> silhouette;
  double z_um = 0;     // the top's height, as ground truth reports it
  cv::Size2d size_um;  // length x width, as ground truth reports it
};

// The IC of spec: leads, bevelled body, top, marking glyphs, pin-1 dimple.
// The marking and the body shade come from spec.seed.
ObjectShape part_shape(const PartSpec& spec);
ObjectShape gripper_shape(const Gripper& gripper);
// A site's print: a frame around its footprint (socket) or a cross (spot), flat on the plate.
ObjectShape site_shape(const Site& site);

// Local um -> world um for an object at `position_um`, turned by angle_deg
// counter-clockwise on screen (y down).
cv::Matx23d world_from_local(cv::Point2d position_um, double angle_deg);
// a then b: (b * a)(x) = b(a(x)).
cv::Matx23d compose(const cv::Matx23d& b, const cv::Matx23d& a);
cv::Point2d apply(const cv::Matx23d& m, cv::Point2d p);

}  // namespace multiscope::sim
