#pragma once
// A simulated world beside the stage node's simulated stage and manipulator:
// what the gripper does to the parts (the simulator's mechanics of a grip).
// Whoever simulates gives it (the nodes never include the simulator); the
// stage node advances it with the stage and the arm, lets it stop closing
// jaws on a part, and publishes it on "stage.world" for the vision node's
// simulated cameras to render.
#include <string>
#include <vector>

#include "multiscope/net/protocol.h"
#include "multiscope/stage/stage.h"

namespace multiscope::nodes {

struct ArmPose {
  stage::StagePosition position;  // the arm, manipulator um
  double wrist_deg = 0;
  double jaw_width_um = 0;
};

class StageWorld {
 public:
  virtual ~StageWorld() = default;
  // The width at which jaws closing with the arm at `arm` meet what lies
  // between them (0: nothing). Called with the manipulator's lock held.
  virtual double contact_width_um(const stage::StagePosition& arm) const = 0;
  // The stage and the arm as they are now: what the world did, one line per event.
  virtual std::vector<std::string> update(const stage::StagePosition& stage, const ArmPose& arm) = 0;
  // The parts and the gripper now (events left empty).
  virtual net::pb::SimWorld state() const = 0;
};

}  // namespace multiscope::nodes
