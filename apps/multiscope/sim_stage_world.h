#pragma once
// The simulator's gripping world (sim/gripping.h) as the stage node's
// simulated world, and its telemetry applied to the scene the vision node's
// simulated cameras render: the glue between the simulator and the nodes,
// which never include each other.
#include <memory>
#include <mutex>

#include "multiscope/nodes/assemble_task.h"
#include "multiscope/nodes/stage_world.h"
#include "multiscope/rig/rig_config.h"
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

// The vision node's assembly on the simulator: the jaws of the simulator's
// gripper taught from renders through the rig (`rig_spec`: a preset or a rig
// file, its geometry as it is), at the heights the assembly of the simulator's
// IC works at; the mount as the rig gives it; focus where the optics blur.
nodes::AssemblySetup simulated_assembly_setup(const std::string& rig_spec, const rig::RigConfig& rig, uint64_t seed);

}  // namespace multiscope::cli
