#pragma once
// A stage::Stage that is the stage node across the network, so that code
// written for a stage (the selective field of view, experiments) drives the
// stage node unchanged. Moves return a future that a background thread
// fulfils by asking the node for the move's status every `poll_ms`
// (RemoteMotions); those questions are also what keeps the node's watchdog
// quiet while a move runs, so a RemoteStage whose process hangs or dies lets
// the stage stop.
#include <future>

#include "multiscope/nodes/remote_motions.h"
#include "multiscope/stage/stage.h"

namespace multiscope::nodes {

class RemoteStage : public stage::Stage {
 public:
  // `limits` are the rig's (the node enforces its own too).
  RemoteStage(net::RequestClientOptions options, stage::StageTravel limits, double poll_ms = 20);

  std::future<stage::MoveResult> move_to(const stage::MoveRequest& request) override;
  void stop(const std::string& why) override;  // the stage only (not the node's manipulator)
  void stop_all(const std::string& why);       // the stage and the node's manipulator
  std::future<stage::MoveResult> home() override;
  void set_velocity(double um_s) override;  // InputError with the node's reason when refused
  double velocity() const override;
  stage::StagePosition position() const override;
  bool moving() const override;
  const stage::StageTravel& limits() const override { return limits_; }

 private:
  std::future<stage::MoveResult> start(net::pb::Envelope e);
  net::pb::StagePosition position_message() const;

  stage::StageTravel limits_;
  RemoteMotions motions_;
};

}  // namespace multiscope::nodes
