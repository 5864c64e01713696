#pragma once
// The simulator's gripping world (sim/gripping.h) as the stage node's
// simulated world, and its telemetry applied to the scene the vision node's
// simulated cameras render: the glue between the simulator and the nodes,
// which never include each other.
#include <memory>
#include <mutex>

#include "multiscope/nodes/stage_world.h"
#include "multiscope/sim/gripping.h"
#include "multiscope/sim/microscope.h"

namespace multiscope::cli {

std::shared_ptr<nodes::StageWorld> gripping_stage_world(sim::Scene scene, sim::GripperMount mount = {});

// The scene a vision node's simulated cameras render, as the stage node's
// "stage.world" last said (the loop thread writes it, the cameras read it).
class RenderedWorld {
 public:
  explicit RenderedWorld(sim::MicroscopeSimulator base) : base_(std::move(base)) {}
  void apply(const net::pb::SimWorld& w);
  sim::MicroscopeSimulator simulator() const;

 private:
  mutable std::mutex mu_;
  sim::MicroscopeSimulator base_;  // the plate and the parts as placed
  std::vector<sim::PlacedPart> parts_;
  std::optional<sim::Gripper> gripper_;
  bool known_ = false;
};

}  // namespace multiscope::cli
