#pragma once
// The simulated workcell for the assembly: the rig's simulated stage under
// the optics, the simulated manipulator with the gripper, and the gripping
// world between them (sim/gripping.h), all on one clock; the rig's cameras
// render the parts and the gripper where the world leaves them.
#include <memory>
#include <optional>
#include <utility>

#include "multiscope/sim/gripping.h"
#include "multiscope/stage/simulated_manipulator.h"
#include "multiscope/stage/simulated_stage.h"
#include "world.h"

namespace multiscope::experiments {

class Workcell {
 public:
  // scene: the parts (and the gripper's shape); arm_start: where the arm is.
  Workcell(const ExperimentRig& rig, sim::Scene scene, stage::StagePosition arm_start,
           stage::StagePosition stage_start = {}, sim::GripperMount mount = {});
  Workcell(const Workcell&) = delete;
  Workcell& operator=(const Workcell&) = delete;

  // Advances stage, manipulator and the gripping world by dt (in 5 ms steps).
  void advance(double dt_s);
  std::vector<cv::Mat> capture() { return capture_views(cameras_); }
  // The simulator with the objects where they are now (for the truth).
  sim::MicroscopeSimulator simulator() const;

  stage::SimulatedStage& stage() { return stage_; }
  stage::SimulatedManipulator& arm() { return arm_; }
  const sim::GrippingWorld& world() const { return world_; }
  camera::CameraSet& cameras() { return cameras_; }
  // A fault: the first time the jaws come below `height_um` above the plate, part 0 is shoved by d_um (as if
  // bumped: not by the jaws), and an event says so.
  void nudge_part_when_jaws_below(double height_um, cv::Point2d d_um);
  // The grip events so far (pushes, slips, ...), in order.
  const std::vector<sim::GripEvent>& events() const { return events_; }

 private:
  void sync();

  stage::SimulatedStage stage_;
  stage::SimulatedManipulator arm_;
  sim::GrippingWorld world_;
  sim::MicroscopeSimulator base_;
  camera::CameraSet cameras_;
  std::vector<sim::GripEvent> events_;
  std::optional<std::pair<double, cv::Point2d>> nudge_;
};

}  // namespace multiscope::experiments
