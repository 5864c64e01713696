#pragma once
// The assembly experiment: an IC at a random pose in the low zoom's field,
// a goal at a random pose on the plate, the gripper parked to one side; the
// task centres and focuses the part, picks it and places it at the goal
// (control/assembly_task.h). Scored against the simulator's truth.
#include <functional>
#include <string>
#include <vector>

#include "multiscope/control/assembly_task.h"
#include "world.h"

namespace multiscope::experiments {

// Faults injected into the runs, to test that the task notices them: what it
// is told differs from the workcell's truth.
struct AssemblyFaults {
  double mount_z_error_um = 0;       // the mount height the task is given, less the true one
  double told_outline_width_um = 0;  // the part's outline (and at most body) width the task plans with (0: true)
  double nudge_um = 0;               // the part shoved this far along x as the jaws come below 400 um (0: not)
  std::string stop_arm_in_leg;       // the manipulator stops (a device fault) a few frames into this leg
  int stop_arm_at_start = 1;         // ... the Nth time it starts (2: a re-placement's)
};

struct AssemblyRunsOptions {
  int runs = 20;
  control::AssemblyOptions task;
  AssemblyFaults faults;
  std::function<void(int done, int total)> progress;
};

struct AssemblyRun {
  int run = 0;
  cv::Point2d start_um;  // the part's plate pose
  double start_angle_deg = 0;
  control::AssemblyGoal goal;  // plate
  control::AssemblyResult task;
  double truth_error_um = NAN, truth_angle_error_deg = NAN;  // the part's true pose against the goal
  cv::Point2d end_um;                                        // the part's true plate position at the end
  std::vector<std::string> grip_events;                      // what the simulator's gripping saw
};

struct AssemblyRunsResult {
  std::string rig;
  int runs = 0, succeeded = 0;  // succeeded: the task says so and the truth is within the goal
  double placement_median_um = NAN, placement_max_um = NAN;  // truth, over runs the task completed
  double angle_median_deg = NAN, angle_max_deg = NAN;
  double cycle_median_s = NAN, cycle_max_s = NAN;
  double mount_z_origin_um = 0;  // the gripper's height as focus found it (the paper rig: the simulator's)
  std::vector<AssemblyRun> list;
};

// The goal the issue sets: within 5 um and 0.5 deg of the target, by the truth.
constexpr double kPlacementGoalUm = 5.0, kAngleGoalDeg = 0.5;

// The jaws of `gripper` (its shape and opening) taught under the high zoom at the heights the assembly of
// `part` works at: the grip's, midway and the safe height (650 um over the plate), with the stage's z where
// the part's top is in focus (optics with a depth of field) or at 0.
std::vector<control::JawModelsAtHeight> teach_jaw_sets(const ExperimentRig& rig, const sim::Gripper& gripper,
                                                       const sim::PartSpec& part);

// Whether the rig's optics blur with the distance to the focal plane (then the assembly focuses the part).
bool has_depth_of_field(const ExperimentRig& rig);

AssemblyRunsResult run_assembly(const ExperimentRig& rig, const AssemblyRunsOptions& options = {});

}  // namespace multiscope::experiments
