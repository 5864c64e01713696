#include "multiscope/control/assembly_plan.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/geometry/convex_overlap.h"

namespace multiscope::control {

namespace {

constexpr double kPi = 3.14159265358979323846;
using Quad = std::vector<cv::Point2d>;

// The world direction of the jaws for a wrist angle (counter-clockwise on screen, y down).
cv::Point2d along(double deg) { return {std::cos(deg * kPi / 180), -std::sin(deg * kPi / 180)}; }
cv::Point2d across(double deg) { return {std::sin(deg * kPi / 180), std::cos(deg * kPi / 180)}; }

Quad box(cv::Point2d c, double angle_deg, double x0, double y0, double x1, double y1) {
  const cv::Point2d u = along(angle_deg), v = across(angle_deg);
  auto at = [&](double x, double y) { return c + u * x + v * y; };
  return {at(x0, y0), at(x1, y0), at(x1, y1), at(x0, y1)};
}

// The angle among a + k * step nearest `near` within [lo, hi]; nullopt when none is.
std::optional<double> nearest_within(double a, double step, double near, double lo, double hi) {
  std::optional<double> best;
  for (int k = -4; k <= 4; ++k) {
    const double c = a + k * step;
    if (c < lo || c > hi) continue;
    if (!best || std::abs(c - near) < std::abs(*best - near)) best = c;
  }
  return best;
}

void validate(const PartFootprint& p) {
  const bool ok = std::isfinite(p.center_um.x) && std::isfinite(p.center_um.y) && std::isfinite(p.angle_deg) &&
                  p.outline_um.width > 0 && p.outline_um.height > 0 && p.body_width_um > 0 &&
                  p.body_width_um <= p.outline_um.height && p.lead_top_um >= 0 && p.top_um > p.lead_top_um;
  if (!ok)
    throw InputError("assembly plan: part '" + p.name +
                     "' needs a finite pose, positive sizes, a body no wider than its outline and its leads' top "
                     "under its top");
}

// The first of `others` a quad overlaps, or nullptr.
const PartFootprint* in_the_way(const Quad& q, const std::vector<PartFootprint>& others) {
  for (const PartFootprint& o : others)
    if (geometry::convex_overlap(q, part_outline(o))) return &o;
  return nullptr;
}

}  // namespace

std::string to_string(Precondition p) {
  switch (p) {
    case Precondition::aligned:
      return "aligned";
    case Precondition::at_height:
      return "at height";
    case Precondition::gripped:
      return "gripped";
    case Precondition::lifted:
      return "lifted";
    case Precondition::released:
      return "released";
    case Precondition::none:
      break;
  }
  return "none";
}

std::vector<cv::Point2d> part_outline(const PartFootprint& p) {
  const double hl = p.outline_um.width / 2, hw = p.outline_um.height / 2;
  return box(p.center_um, p.angle_deg, -hl, -hw, hl, hw);
}

std::vector<std::vector<cv::Point2d>> jaw_footprints(cv::Point2d tip, double wrist_deg, double opening_um,
                                                     const GripperReach& r) {
  const double o = opening_um / 2;  // each jaw as its bounding box: the tapered jaw lies inside it
  return {box(tip, wrist_deg, -r.jaw_length_um, o, 0, o + r.jaw_width_um),
          box(tip, wrist_deg, -r.jaw_length_um, -o - r.jaw_width_um, 0, -o)};
}

AssemblyPlan plan_assembly(const PartFootprint& part, const AssemblyGoal& goal, double now_wrist_deg,
                           const std::vector<PartFootprint>& others, const GripperReach& r) {
  validate(part);
  for (const PartFootprint& o : others) validate(o);
  if (!std::isfinite(goal.center_um.x) || !std::isfinite(goal.center_um.y) || !std::isfinite(goal.angle_deg))
    throw InputError("assembly plan: the goal's pose is not finite");
  AssemblyPlan plan;
  // Jaws along the part's length; of its two ends the wrist turns to the nearer.
  const std::optional<double> grip_wrist =
      nearest_within(part.angle_deg, 180, now_wrist_deg, r.wrist_min_deg, r.wrist_max_deg);
  if (!grip_wrist) return plan.why = "the wrist cannot turn to the part's angle", plan;
  const double turn = part.angle_deg - *grip_wrist;  // 0 or 180 (mod 360)
  const std::optional<double> goal_wrist =
      nearest_within(goal.angle_deg - turn, 360, *grip_wrist, r.wrist_min_deg, r.wrist_max_deg);
  if (!goal_wrist) return plan.why = "the wrist cannot turn to the goal's angle", plan;
  plan.grip_turn_deg = std::remainder(turn, 360.0) == 0 ? 0.0 : 180.0;
  plan.grip_width_um = part.body_width_um;

  const double open = part.outline_um.height + 2 * r.open_clearance_um;  // clear of the leads, not only the body
  const double grip_h = (part.lead_top_um + part.top_um) / 2;            // above the leads, on the body's side
  double tallest = part.top_um;
  for (const PartFootprint& o : others) tallest = std::max(tallest, o.top_um);
  const double safe_h = tallest + r.clearance_um + grip_h;  // the held part's base clears every top
  const cv::Point2d grip_tip = part.center_um + along(*grip_wrist) * r.grip_depth_um;
  const cv::Point2d goal_tip = goal.center_um + along(*goal_wrist) * r.grip_depth_um;

  for (const Quad& jaw : jaw_footprints(grip_tip, *grip_wrist, open, r))
    if (const PartFootprint* o = in_the_way(jaw, others))
      return plan.why = "part '" + o->name + "' is in the jaws' way at the grip", plan;
  PartFootprint placed = part;
  placed.center_um = goal.center_um, placed.angle_deg = goal.angle_deg;
  if (const PartFootprint* o = in_the_way(part_outline(placed), others))
    return plan.why = "the goal is occupied by part '" + o->name + "'", plan;
  for (const Quad& jaw : jaw_footprints(goal_tip, *goal_wrist, open, r))
    if (const PartFootprint* o = in_the_way(jaw, others))
      return plan.why = "part '" + o->name + "' is in the jaws' way at the goal", plan;

  const double close_to = std::max(0.0, part.body_width_um - 200);  // past the part: the jaws stop on it
  plan.legs = {
      {"approach", {grip_tip, safe_h, *grip_wrist, open}, Precondition::none, false},
      {"descend", {grip_tip, grip_h, *grip_wrist, NAN}, Precondition::aligned, true},
      {"close", {grip_tip, grip_h, *grip_wrist, close_to}, Precondition::at_height, true},
      {"lift", {grip_tip, safe_h, *grip_wrist, NAN}, Precondition::gripped, false},
      {"travel", {goal_tip, safe_h, *goal_wrist, NAN}, Precondition::lifted, false},
      {"lower", {goal_tip, grip_h, *goal_wrist, NAN}, Precondition::gripped, true},
      {"release", {goal_tip, grip_h, *goal_wrist, open}, Precondition::at_height, true},
      {"retract", {goal_tip, safe_h, *goal_wrist, NAN}, Precondition::released, false},
  };
  plan.ok = true;
  return plan;
}

}  // namespace multiscope::control
