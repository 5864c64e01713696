#include "workcell.h"

#include <algorithm>

#include "multiscope/rig/rig_cameras.h"
#include "multiscope/sim/sim_camera.h"

namespace multiscope::experiments {

namespace {
// The rig's travel with z from 500 um below the plate's focus: focus on the plate needs samples either side of it.
stage::StageTravel travel_with_room_below(stage::StageTravel t) {
  t.z_min_um = std::min(t.z_min_um, -500.0);
  return t;
}
}  // namespace

Workcell::Workcell(const ExperimentRig& rig, sim::Scene scene, stage::StagePosition arm_start,
                   stage::StagePosition stage_start, sim::GripperMount mount)
    : stage_(travel_with_room_below(rig.rig.stage), {}, stage_start),
      arm_(stage::SimulatedManipulator::default_travel(), {}, {}, arm_start,
           scene.gripper ? scene.gripper->opening_um : 800),
      world_(std::move(scene), mount),
      base_(simulator_with(rig, {}, std::nullopt)),
      cameras_(rig::open_rig_cameras(
          rig.rig, sim::camera_sources([this] { return simulator(); }, [this] { return stage_.position(); }))) {
  arm_.set_contact([this](const stage::StagePosition& p) { return world_.contact_width_um(p); });
  sync();
}

sim::MicroscopeSimulator Workcell::simulator() const {
  return base_.with_objects(world_.scene().parts, world_.scene().gripper);
}

void Workcell::sync() {
  const stage::StagePosition s = stage_.position();
  const sim::Gripper g = world_.gripper_at(arm_.position(), arm_.wrist_angle_deg(), arm_.jaw_width_um());
  if (nudge_ && g.z_um + s.z_um < nudge_->first && !world_.held()) {
    world_.displace(0, nudge_->second, 0);
    events_.push_back({sim::GripEventKind::pushed, 0, "nudged by the fault"});
    nudge_.reset();
  }
  for (sim::GripEvent& e : world_.update(g, {s.x_um, s.y_um, s.z_um})) {
    events_.push_back(std::move(e));
  }
}

void Workcell::nudge_part_when_jaws_below(double height_um, cv::Point2d d_um) { nudge_ = {height_um, d_um}; }

void Workcell::advance(double dt_s) {
  while (dt_s > 0) {
    const double h = std::min(dt_s, 0.005);
    stage_.advance(h);
    arm_.advance(h);
    sync();
    dt_s -= h;
  }
}

}  // namespace multiscope::experiments
