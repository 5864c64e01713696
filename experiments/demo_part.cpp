#include "demo_part.h"

#include "multiscope/common/error.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/sim/sim_camera.h"

namespace multiscope::experiments {

bool ensure_demo_part(db::PartsDb& db, const rig::RigConfig& rig, const sim::MicroscopeSimulator& simulator) {
  if (db.contains(kDemoPartName)) return false;
  const sim::PlacedPart* ic = nullptr;
  for (const auto& p : simulator.scene().parts)
    if (p.spec.name == kDemoPartName) {
      ic = &p;
      break;
    }
  if (!ic) throw InputError(std::string("demo part: the simulator's scene has no part named ") + kDemoPartName);
  if (size_t(simulator.camera_count()) != rig.cameras.size())
    throw InputError("demo part: the rig " + rig.name + " has " + std::to_string(rig.cameras.size()) +
                     " cameras, the simulator " + std::to_string(simulator.camera_count()));
  // Frame 0 at the stage origin, through the rig's cameras and their pipelines.
  camera::CameraSet cams = rig::open_rig_cameras(rig, sim::camera_sources(
                                                          simulator, [] { return stage::StagePosition{}; }, 0));
  const std::vector<cv::Mat> frames = cams.capture().filtered;
  std::vector<geometry::ViewGeometry> views;
  for (const auto& c : rig.cameras) views.push_back(c.geometry);
  // The whole outline, leads included: they are the part's most distinctive
  // edges. RotatedRect turns clockwise; the scene's angles counter-clockwise.
  const sim::PartSpec& s = ic->spec;
  const cv::RotatedRect region_um(cv::Point2f(float(ic->x_um), float(ic->y_um)),
                                  cv::Size2f(float(s.length_um), float(s.width_um + 2 * s.lead_length_um)),
                                  float(-ic->angle_deg));
  db::NewPart part;
  part.name = kDemoPartName;
  part.description = "the demo's IC (simulator, " + rig.name + " rig)";
  part.size_um = {s.length_um, s.width_um};
  part.grasp_um = cv::Point2d(0, 0);  // across the body's middle, between the leads
  part.notes = "taught automatically on a fresh set-up from a render at the stage origin";
  return db.add_if_missing(part, db::teach_from_region_um(kDemoPartName, frames, views, region_um, part.size_um));
}

}  // namespace multiscope::experiments
