#pragma once
// The gripper's height from focus. The jaws hang from the manipulator, so the
// stage's z does not focus them; the manipulator's z does, and the
// manipulator is a Stage: autofocus on the arm's z finds the arm z at which
// the jaws' tips are sharp in the fine view. The stage z at which the plate
// is sharp there puts that focal plane at a known height over the plate:
// with the plate in focus at stage z P, the focal plane is at world z -P
// (world z 0: the plate with the stage's z at 0; the stage's +z lowers it).
// So with the jaws sharp at arm z A, they are at world z
//   z_origin + arm z, where z_origin = -P - A,
// and at z_origin + arm z + stage z above the plate. That is the mount
// height the path estimate and the grip heights use. The measured face is the
// jaws' imaged (upper) one; the simulator's jaws are one face at their z.
#include <optional>
#include <string>
#include <vector>

#include "multiscope/focus/autofocus.h"

namespace multiscope::focus {

struct GripperHeight {
  bool succeeded = false;
  std::string reason;
  double z_origin_um = 0;  // the jaws' world z with the arm's z at 0
  AutofocusResult focus;   // the search on the arm's z
};

// io's cameras with `arm` as the focused axis: the captures' own records of
// the stage are left out, since they say where the stage is, not the arm
// (capture_z_um then reads the arm's settled position).
FocusIO arm_focus_io(const FocusIO& io, stage::Stage& arm);

// Focuses the arm (arm_io's stage, from arm_focus_io) on the jaws' regions
// (target_regions around the tips) and gives the mount height for the plate
// in focus at stage z plate_focus_stage_z_um. The arm is left at the focus.
// A search that finds no peak is a result with succeeded = false.
GripperHeight gripper_height_from_focus(FocusIO& arm_io, const std::vector<std::optional<Region>>& jaw_regions,
                                        double plate_focus_stage_z_um, const AutofocusOptions& options = {});

// The jaws' height above the plate for a mount height, arm z and stage z.
inline double jaw_height_above_plate_um(double z_origin_um, double arm_z_um, double stage_z_um) {
  return z_origin_um + arm_z_um + stage_z_um;
}

}  // namespace multiscope::focus
