#pragma once
// The gripper's path for one pick and place (the paper's §4 strategy, after
// the selective field of view and focus): from where the part is to where it
// must go, as legs of waypoints for the manipulator, each with the condition
// that must hold before it runs. The plan is geometry only; the task servos
// each leg with the views and checks its precondition (control docs).
//
//   approach  above the part at the safe height, jaws open and turned to it
//   descend   to the grip height                 (pre: aligned)
//   close     on the part                         (pre: at height)
//   lift      to the safe height                  (pre: gripped)
//   travel    above the goal, turned to its angle (pre: gripped, lifted)
//   lower     until the part rests on the plate   (pre: gripped)
//   release   open the jaws                       (pre: at height)
//   retract   up to the safe height               (pre: released)
//
// Heights are of the jaws' underside above the plate; positions are the
// jaws' tip midpoint, in the frame of the part and goal (the task's: plate
// um); wrist angles are the jaws' direction.
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace multiscope::control {

// A part as the vision sees it: its body's centre and angle (um and degrees,
// in the frame the plan is made in: the task plans on the plate), its outline (length along its angle x width across,
// leads included), its top and its leads' top above the plate.
struct PartFootprint {
  std::string name;
  cv::Point2d center_um;
  double angle_deg = 0;
  cv::Size2d outline_um{1200, 760};
  double body_width_um = 600;  // what the jaws close on
  double top_um = 300;
  double lead_top_um = 100;
};

struct AssemblyGoal {
  cv::Point2d center_um;
  double angle_deg = 0;
};

struct GripperReach {
  double jaw_length_um = 1800;     // of the jaws behind the tips (their footprint)
  double jaw_width_um = 220;       // at the base, the widest
  double grip_depth_um = 650;      // the part's centre this far behind the tips
  double open_clearance_um = 100;  // the open jaws this much wider than the part's outline on each side
  double clearance_um = 150;       // the safe height: this far above the tallest part (the held one's base)
  // The wrist's reach the plan may use: the manipulator's (+-200) less room for the turns that take out the
  // wrist's measured offset and the corrections.
  double wrist_min_deg = -190, wrist_max_deg = 190;
};

struct Waypoint {
  cv::Point2d tip_um;
  double height_um = 0;  // the jaws' underside above the plate
  double wrist_deg = 0;
  double jaw_width_um = NAN;  // NaN: the jaws do not move on this leg
};

enum class Precondition { none, aligned, at_height, gripped, lifted, released };
std::string to_string(Precondition p);

struct PlanLeg {
  std::string name;
  Waypoint to;
  Precondition precondition = Precondition::none;
  bool fine = false;  // servoed in the high zoom
};

struct AssemblyPlan {
  bool ok = false;
  std::string why;  // when not: what blocks it (a neighbour in the jaws' way, the goal occupied, the wrist's reach)
  double grip_turn_deg = 0;  // the part's angle less the wrist's while held (0 or 180)
  double grip_width_um = 0;  // the width the jaws should stop at
  std::vector<PlanLeg> legs;
};

// The plan for `part` to `goal` with the jaws now at wrist angle now_wrist_deg;
// `others` are the other tracked parts, kept clear of. InputError for a part
// whose sizes are not positive, or heights out of order.
AssemblyPlan plan_assembly(const PartFootprint& part, const AssemblyGoal& goal, double now_wrist_deg,
                           const std::vector<PartFootprint>& others, const GripperReach& reach = {});

// The jaws' two footprints (convex quads) for a tip, wrist angle and opening.
std::vector<std::vector<cv::Point2d>> jaw_footprints(cv::Point2d tip_um, double wrist_deg, double opening_um,
                                                     const GripperReach& reach);
// A part's outline as a quad.
std::vector<cv::Point2d> part_outline(const PartFootprint& p);

}  // namespace multiscope::control
