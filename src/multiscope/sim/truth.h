#pragma once
// Ground truth of one simulated frame: every object's pose in world um and in
// each view's pixels, and how much of it each view sees. Plain structs, with
// a JSON form (one object per frame) for the CLI and the experiments.
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "multiscope/geometry/view_geometry.h"
#include "multiscope/sim/optics.h"
#include "multiscope/sim/scene.h"

namespace multiscope::sim {

// none: no pixel of the object's outline is in the image; full: the whole
// outline (body and leads; both jaws) is inside; partial: anything between.
enum class Visibility { none, partial, full };
std::string to_string(Visibility v);                      // "none", "partial", "full"
Visibility visibility_from_string(const std::string& s);  // InputError otherwise

struct ViewTruth {
  std::string view;       // the view's name
  cv::Point2d center_px;  // pixel centres at integers
  double angle_deg = 0;   // world angle + the view's rotation
  cv::Size2d size_px;     // size_um in this view's pixels
  double opening_px = 0;  // gripper only
  Visibility visibility = Visibility::none;
};

// One surface of an object (a part's top and leads, the gripper's jaws):
// how high it is and how blurred each view sees it.
struct SurfaceTruth {
  std::string name;             // "top", "leads", "jaws"
  double height_um = 0;         // above the plate
  double z_um = 0;              // world height (0: the plate with the stage's z at 0; up: towards the optics)
  std::vector<double> blur_px;  // defocus sigma per view, in camera order
};

struct ObjectTruth {
  std::string kind;              // "part", "gripper" or "site"
  std::string name;              // the part's spec name, "gripper", or the site's name
  int index = 0;                 // position in Scene::parts or Scene::sites (0 for the gripper)
  cv::Point2d plate_um;          // parts: pose on the plate; gripper: = world_um
  cv::Point2d world_um;          // plate_um + stage for parts
  double angle_deg = 0;          // world
  cv::Size2d size_um;            // body length x width (part), jaw length x outer span (gripper)
  double height_um = 0;          // part top / gripper jaws above the plate
  double opening_um = 0;         // gripper only
  std::vector<ViewTruth> views;  // one per camera, in camera order
  std::vector<SurfaceTruth> surfaces;
};

struct FrameTruth {
  uint64_t frame_index = 0;
  cv::Point2d stage_um;
  double stage_z_um = 0;
  double plate_z_um = 0;                      // the plate's world height: -stage_z_um
  std::vector<geometry::ViewGeometry> views;  // the cameras' true geometry
  // Per view, in camera order: the focal plane's world height and the depth
  // of field (infinite: no defocus). A surface on the plate h um above it is
  // in focus in view v with the stage's z at h - focus_z_um[v].
  std::vector<double> focus_z_um, depth_of_field_um;
  std::vector<ObjectTruth> objects;  // parts in scene order, then the gripper, then the sites
};

// The truth of a scene seen through these optics with the stage at stage_um (x, y, z).
FrameTruth frame_truth(const OpticsPreset& optics, const Scene& scene, cv::Point3d stage_um, uint64_t frame_index = 0);

void to_json(nlohmann::json& j, const FrameTruth& t);
void from_json(const nlohmann::json& j, FrameTruth& t);  // InputError on missing or bad fields

}  // namespace multiscope::sim
