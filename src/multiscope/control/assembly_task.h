#pragma once
// One pick and place under visual feedback (the paper's §4, Fig. 11 and
// after): centre the part in the high zoom (selective field of view), focus
// (a step the caller supplies), plan the gripper's legs (assembly_plan.h) in
// plate coordinates, and run each leg: check its precondition, command the
// manipulator, then servo the jaws' tip onto the leg's waypoint from the
// tracked jaws (track/gripper_path.h) until it is within tolerance with the
// arm at rest. The stage brings the part, then the goal, under the high
// zoom, so the fine legs are measured where the views are finest and the arm
// works near the optical axis. Heights come from the manipulator's z and the
// mount height focus found. Finally the placed part is found again near the
// goal and its pose measured.
#include <functional>
#include <string>
#include <vector>

#include "multiscope/control/assembly_plan.h"
#include "multiscope/control/selective_fov.h"
#include "multiscope/stage/manipulator.h"
#include "multiscope/track/gripper_path.h"

namespace multiscope::control {

struct AssemblyLegReport {
  std::string name;
  double time_s = 0;
  bool ok = false;
  std::string why;
};

struct AssemblyIO {
  std::function<std::vector<cv::Mat>()> capture;  // every view, through its pipeline
  std::function<void(double dt_s)> wait;          // simulated: advance the clocks; real: sleep
  stage::Stage* stage = nullptr;                  // moves the plate
  stage::Manipulator* manipulator = nullptr;      // moves the gripper
  double mount_z_origin_um = 0;                   // the jaws' world z at arm z 0 (focus::gripper_height_from_focus)
  // Optional: focuses the centred part, as the tracker last saw it (the stage's z), and says how long it took
  // (seconds on wait's clock); false with why when it failed.
  std::function<bool(const track::TargetState& part, std::string& why, double& time_s)> focus;
  // Optional: where the stage was when the last captured frames were taken (cameras that lag the stage's
  // position; the selective field of view plans its moves from it, as ServoIO::frame_stage).
  std::function<std::optional<stage::StagePosition>()> frame_stage;
  // Optional: told when a leg starts (its name) and ends (its report), to follow the task's progress.
  std::function<void(const std::string& leg)> leg_started;
  std::function<void(const AssemblyLegReport& leg)> leg_ended;
  // Optional: the path planned (the legs' waypoints, as AssemblyResult::planned_path) each time a pick and
  // place is planned, and the tip as each frame measures it (as executed_path).
  std::function<void(const std::vector<cv::Point3d>& planned)> planned;
  std::function<void(const cv::Point3d& tip)> tip_seen;
};

// Models of both jaws taught with their tips at world height z_um: their blur in each view depends on it.
struct JawModelsAtHeight {
  double z_um = 0;
  track::TargetModel plus, minus;
};

// The tracker's targets: the part, its two jaws, and the other parts to keep clear of.
struct AssemblyTargets {
  int part = 0, plus_jaw = 1, minus_jaw = 2;
  std::vector<int> others;
  PartFootprint shape;            // the part's sizes and heights (its pose comes from the tracker)
  track::TargetModel part_model;  // to find the placed part again
  // The jaws taught at several heights: each frame searches them with the set taught nearest the jaws'
  // height (the arm's z and the mount). Empty: the models they were added with, at every height.
  std::vector<JawModelsAtHeight> jaw_models;
};

struct AssemblyOptions {
  double coarse_tolerance_um = 15;  // legs in the open
  double fine_tolerance_um = 2.0;   // legs at the part: descend, close, lower, release
  int settle_frames = 3;            // frames averaged, the arm at rest, to measure the tip
  int fine_settle_frames = 8;       // ... at the part, where the angle is held to the fine tolerance
  int max_corrections = 6;          // per leg
  double frame_interval_s = 1.0 / 30;
  double align_tolerance_deg = 1.0;         // the jaws against the part's angle before descending
  double wrist_tolerance_deg = 0.2;         // the fine legs turn the jaws to within this of their angle (measured)
  double coarse_wrist_tolerance_deg = 1.0;  // the legs in the open
  double max_wrist_correction_deg = 10;     // a measured angle further off than this is a tracking failure
  double grip_tolerance_um = 40;            // the jaws' stop against the part's width
  double moved_tolerance_um = 25;           // the part further than this from where the plan has it: pushed
  double find_radius_um = 300;              // the placed part is looked for this far around the goal
  double jaw_hint_radius_um = 150;          // a lost jaw is taken back this near where the other says it is
  // Two jaws seen further apart than the manipulator's opening by more than this (across or along), or at
  // angles this far apart, are not both the jaws: the one further from where the arm's moves put it is
  // taken back where the other says it is.
  double jaw_mismatch_um = 100, jaw_mismatch_deg = 15;
  double leg_timeout_s = 20;
  // Placed further off than this (vision), the part is picked and placed again, aimed to cancel the error.
  double replace_above_um = 2.5, replace_above_deg = 0.3;
  int max_replacements = 1;
  ServoOptions centre;  // the selective field of view
  GripperReach reach;
};

struct AssemblyResult {
  bool succeeded = false;
  std::string reason, failed_leg;
  cv::Point2d placed_plate_um;  // the part as found after the retract (plate coordinates)
  double placed_angle_deg = 0;
  double placement_error_um = NAN, angle_error_deg = NAN;  // vision, against the goal
  double time_s = 0;
  int replacements = 0;  // picked and placed again to correct the placement
  std::vector<AssemblyLegReport> legs;
  std::vector<cv::Point3d> planned_path;   // the legs' waypoints: tip (plate um) and height
  std::vector<cv::Point3d> executed_path;  // the estimated tip (plate um) and height, per frame
};

// Picks targets.part and places it at goal_plate (plate um and degrees).
AssemblyResult assemble(track::MultiViewTracker& tracker, const AssemblyTargets& targets,
                        const AssemblyGoal& goal_plate, int high_view, AssemblyIO& io,
                        const AssemblyOptions& options = {});

}  // namespace multiscope::control
