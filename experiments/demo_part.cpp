#include "demo_part.h"

#include "multiscope/common/error.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/focus/autofocus.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/sim/sim_camera.h"
#include "multiscope/stage/simulated_stage.h"

namespace multiscope::experiments {

namespace {
// The views with the part's top focused in the high zoom (autofocus on the
// stage's z over the part, from the stage origin), through the rig's cameras
// and their pipelines; the demo measures the part there, and a model taught
// with the top blurred scores the focused part lower (89 against 96). Where
// autofocus finds no peak (optics without defocus) the stage stays at the
// origin. `focused` gets whether autofocus found the top.
std::vector<cv::Mat> focused_frames(const rig::RigConfig& rig, const sim::MicroscopeSimulator& simulator,
                                    const std::vector<geometry::ViewGeometry>& views, const sim::PlacedPart& ic,
                                    bool& focused) {
  stage::SimulatedStage st(rig.stage);
  camera::CameraSet cams = rig::open_rig_cameras(rig, sim::camera_sources(
                                                          simulator, [&st] { return st.position(); }, 0));
  focus::FocusIO io;
  io.cameras = &cams;
  io.stage = &st;
  io.wait = [&st](double dt) { st.advance(dt); };
  const cv::Size2d body_um(ic.spec.length_um, ic.spec.width_um);
  focused = focus::autofocus(io, focus::target_regions(views, {ic.x_um, ic.y_um}, ic.angle_deg, body_um)).succeeded;
  return cams.capture().filtered;
}
}  // namespace

db::PartShape demo_part_shape(const sim::PartSpec& s) {
  return {s.height_um, s.lead_height_fraction * s.height_um, s.width_um + 2 * s.lead_length_um};
}

bool ensure_demo_part(db::PartsDb& db, const rig::RigConfig& rig, const sim::MicroscopeSimulator& simulator) {
  if (db.contains(kDemoPartName)) {
    // A database taught before parts had heights gets the simulator's, which assembly needs.
    if (!db.get(kDemoPartName).shape) db.set_shape(kDemoPartName, demo_part_shape(sim::PlacedPart{}.spec));
    return false;
  }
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
  std::vector<geometry::ViewGeometry> views;
  for (const auto& c : rig.cameras) views.push_back(c.geometry);
  bool focused = false;
  const std::vector<cv::Mat> frames = focused_frames(rig, simulator, views, *ic, focused);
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
  part.notes = std::string("taught automatically on a fresh set-up from a render at the stage origin") +
               (focused ? ", its top focused in the high zoom" : "");
  part.shape = demo_part_shape(s);
  return db.add_if_missing(part, db::teach_from_region_um(kDemoPartName, frames, views, region_um, part.size_um));
}

}  // namespace multiscope::experiments
