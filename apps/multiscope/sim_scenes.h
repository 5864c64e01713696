#pragma once
// The scenes the CLI renders: the simulate command's two ICs and gripper, and
// the bare textured plate that calibration matches.
#include "multiscope/sim/scene.h"

namespace multiscope::cli {

inline sim::Scene two_parts_and_gripper(uint64_t seed) {
  sim::Scene s = sim::default_scene(seed);
  s.parts.clear();
  sim::PlacedPart a, b;
  a.spec.seed = seed * 2 + 1;
  a.x_um = -700, a.y_um = 300, a.angle_deg = 20;
  b.spec.seed = seed * 2 + 2;
  b.x_um = 700, b.y_um = -300, b.angle_deg = -35;
  s.parts = {a, b};
  sim::Gripper g;
  g.x_um = -1100, g.y_um = -700, g.angle_deg = 10;
  s.gripper = g;
  return s;
}

inline sim::Scene bare_plate(uint64_t seed) {
  sim::Scene s = sim::default_scene(seed);
  s.parts.clear();
  s.gripper.reset();
  return s;
}

}  // namespace multiscope::cli
