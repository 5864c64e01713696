#pragma once
// A stage::Manipulator that is a stage node's manipulator across the network
// (its ArmMoveTo, SetJaws and TurnWrist), so that the assembly task drives the
// node's gripper unchanged. Like RemoteStage, every running move is polled
// (RemoteMotions), which keeps the node's watchdog quiet: a client that hangs
// or dies lets the manipulator stop.
//
// The node has no velocity setting for the arm: the one set here is the speed
// of every arm move that names none. home() lifts the arm to the top of its
// travel over (0, 0): clear of the plate, which its bottom is not.
#include <future>

#include "multiscope/nodes/remote_motions.h"
#include "multiscope/stage/manipulator.h"

namespace multiscope::nodes {

class RemoteManipulator : public stage::Manipulator {
 public:
  // `limits`, `jaws` and `wrist` are the rig's (the node enforces its own too).
  RemoteManipulator(net::RequestClientOptions options, stage::StageTravel limits, stage::JawLimits jaws = {},
                    stage::WristLimits wrist = {}, double poll_ms = 20);

  std::future<stage::MoveResult> move_to(const stage::MoveRequest& request) override;
  void stop(const std::string& why) override;  // the arm, the jaws and the wrist (not the stage)
  std::future<stage::MoveResult> home() override;
  void set_velocity(double um_s) override;  // InputError above the limit
  double velocity() const override { return velocity_um_s_; }
  stage::StagePosition position() const override;
  bool moving() const override { return state().moving(); }
  const stage::StageTravel& limits() const override { return limits_; }

  std::future<stage::JawResult> set_jaws(const stage::JawRequest& request) override;
  double jaw_width_um() const override { return state().jaw_width_um(); }
  bool jaws_moving() const override { return state().jaws_moving(); }
  const stage::JawLimits& jaw_limits() const override { return jaw_limits_; }

  std::future<stage::WristResult> turn_wrist(const stage::WristRequest& request) override;
  double wrist_angle_deg() const override { return state().wrist_deg(); }
  bool wrist_moving() const override { return state().wrist_moving(); }
  const stage::WristLimits& wrist_limits() const override { return wrist_limits_; }

  // The manipulator now; RuntimeFailure when the node has none or does not answer.
  net::pb::ArmState state() const;

 private:
  stage::StageTravel limits_;
  stage::JawLimits jaw_limits_;
  stage::WristLimits wrist_limits_;
  double velocity_um_s_;
  RemoteMotions motions_;
};

}  // namespace multiscope::nodes
