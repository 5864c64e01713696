#include "assembly_runs.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "multiscope/common/error.h"
#include "multiscope/focus/gripper_height.h"
#include "multiscope/focus/target_region.h"
#include "workcell.h"

namespace multiscope::experiments {

namespace {

constexpr double kTrueMountZ = -1000;  // sim::GripperMount's default: the arm's z 0 at world z -1000

cv::Point2d optical_centre(const ExperimentRig& rig) {
  const geometry::ViewGeometry& v = rig.views.at(size_t(rig.rig.reference_camera()));
  return v.to_um({(v.size_px.width - 1) / 2.0, (v.size_px.height - 1) / 2.0});
}

bool has_defocus(const ExperimentRig& rig) {
  for (const sim::CameraOptics& c : rig.optics.cameras)
    if (std::isfinite(c.depth_of_field_um)) return true;
  return false;
}

// What every run shares: the models, the gripper's parking pose, the heights.
struct AssemblyKit {
  track::TargetModel part;
  std::vector<track::TargetModel> jaws;              // at the safe height, where the jaws start
  std::vector<control::JawModelsAtHeight> jaw_sets;  // at the grip's height, midway and the safe height
  sim::Gripper park;                                 // the gripper's shape and where it waits (world)
  double look_z_um = 0;  // the stage's z the part is taught and looked at (its top in focus)
  double mount_z_origin_um = kTrueMountZ;
};

// The arm's z that holds the jaws at the plan's safe height (650 um) with the stage's z at stage_z_um.
double safe_arm_z(const AssemblyKit& k, double stage_z_um) { return 650 - k.mount_z_origin_um - stage_z_um; }

// The mount's height, by focus on the arm's z over the jaws (the plate's focus found first, on the bare plate;
// then the plate lowered 600 um, out of the jaws' way).
double mount_height_from_focus(const ExperimentRig& rig, const sim::Gripper& g) {
  const cv::Point2d c = optical_centre(rig);
  sim::Scene bare = scene_with(rig, {}, g);
  Workcell cell(rig, bare, {c.x + 300, c.y - 250, 1300}, {0, 0, 0});
  focus::FocusIO io;
  io.cameras = &cell.cameras();
  io.stage = &cell.stage();
  io.wait = [&](double dt) { cell.advance(dt); };
  // A patch of bare plate clear of the jaws (tips at x + 300, y - 250, back along -x, 480 to 700 um either side).
  const auto plate = focus::target_regions(rig.views, {c.x + 900, c.y + 700}, 0, {500, 500}, 1.0);
  const focus::AutofocusResult p = focus::autofocus(io, plate);
  if (!p.succeeded) throw RuntimeFailure("experiment assembly: no focus on the plate: " + p.reason);
  // The plate well below the focal plane, so that the jaws can pass through it (the plate stops them).
  std::future<stage::MoveResult> down = cell.stage().move_to({{0, 0, p.z_um + 600}, 0, 10});
  while (down.wait_for(std::chrono::seconds(0)) != std::future_status::ready) cell.advance(0.01);
  focus::FocusIO arm_io = focus::arm_focus_io(io, cell.arm());
  const cv::Point2d jaw = cv::Point2d(c.x + 300 - 300, c.y - 250) + track::jaw_normal(0) * (g.opening_um / 2 + 60);
  const focus::GripperHeight h =
      focus::gripper_height_from_focus(arm_io, focus::target_regions(rig.views, jaw, 0, {600, 260}, 1.0), p.z_um);
  if (!h.succeeded) throw RuntimeFailure("experiment assembly: no focus on the jaws: " + h.reason);
  return h.z_origin_um;
}

AssemblyKit make_kit(const ExperimentRig& rig) {
  AssemblyKit k;
  const cv::Point2d c = optical_centre(rig);
  // Parked clear of where the parts start (y from -900 um, with leads to -1280), in the low zoom's field.
  k.park.x_um = c.x + 1200, k.park.y_um = c.y - 1950, k.park.angle_deg = 0, k.park.opening_um = 960;
  const bool focus = has_defocus(rig);
  const sim::PartSpec spec = ic_part(7, {0, 0}, 0).spec;
  k.look_z_um = focus ? spec.height_um : 0.0;
  k.part = teach_part(rig, spec, 4, k.look_z_um);
  k.jaw_sets = teach_jaw_sets(rig, k.park, spec);
  k.jaws = {k.jaw_sets.back().plus, k.jaw_sets.back().minus};
  if (focus) k.mount_z_origin_um = mount_height_from_focus(rig, k.park);
  return k;
}

control::PartFootprint footprint_of(const sim::PartSpec& s) {
  control::PartFootprint p;
  p.name = s.name;
  p.outline_um = {s.length_um, s.width_um + 2 * s.lead_length_um};
  p.body_width_um = s.width_um;
  p.top_um = s.height_um;
  p.lead_top_um = s.lead_height_fraction * s.height_um;
  return p;
}

// The stage's z that puts the tracked part's top in focus (autofocus), as the task's focus step.
std::function<bool(const track::TargetState&, std::string&, double&)> focus_step(const ExperimentRig& rig,
                                                                                 Workcell& cell) {
  return [&rig, &cell](const track::TargetState& s, std::string& why, double& time_s) {
    if (!s.tracked) return why = "the part is not tracked", false;
    focus::FocusIO io;
    io.cameras = &cell.cameras();
    io.stage = &cell.stage();
    io.wait = [&cell](double dt) { cell.advance(dt); };
    const focus::AutofocusResult a =
        focus::autofocus(io, focus::target_regions(rig.views, s.um, s.angle_deg, s.size_um));
    time_s = a.time_s;
    return a.succeeded || (why = a.reason, false);
  };
}

AssemblyRun assemble_once(const ExperimentRig& rig, const AssemblyKit& kit, const sim::PlacedPart& part,
                          const control::AssemblyGoal& goal, double wrist_offset_deg,
                          const control::AssemblyOptions& opt, const AssemblyFaults& faults) {
  const bool focus = has_defocus(rig);
  sim::GripperMount mount;
  mount.wrist_offset_deg = wrist_offset_deg;  // the task does not know it: it measures it
  Workcell cell(rig, scene_with(rig, {part}, kit.park), {kit.park.x_um, kit.park.y_um, safe_arm_z(kit, 0)}, {0, 0, 0},
                mount);
  if (faults.nudge_um != 0) cell.nudge_part_when_jaws_below(400, {faults.nudge_um, 0});
  track::MultiViewTracker tracker(rig.views);
  control::AssemblyTargets tg;
  tg.part = tracker.add_target(kit.part);
  for (const double side : {1.0, -1.0}) {
    const cv::Point2d corner = cv::Point2d(kit.park.x_um, kit.park.y_um) +
                               track::jaw_normal(kit.park.angle_deg) * (side * kit.park.opening_um / 2);
    tracker.add_target(kit.jaws[side > 0 ? 0 : 1], corner, kit.park.angle_deg);
  }
  tg.plus_jaw = 1, tg.minus_jaw = 2;
  tg.shape = footprint_of(part.spec);
  if (faults.told_outline_width_um > 0) {
    tg.shape.outline_um.height = faults.told_outline_width_um;
    tg.shape.body_width_um = std::min(tg.shape.body_width_um, faults.told_outline_width_um);
  }
  tg.part_model = kit.part;
  tg.jaw_models = kit.jaw_sets;
  control::AssemblyIO io;
  io.capture = [&cell] { return cell.capture(); };
  io.wait = [&cell](double dt) { cell.advance(dt); };
  io.stage = &cell.stage();
  io.manipulator = &cell.arm();
  int stop_in_frames = -1;  // the injected stop's countdown: frames of the arm moving in the faulty leg
  if (!faults.stop_arm_in_leg.empty()) {
    io.leg_started = [&, starts = 0](const std::string& leg) mutable {
      const bool faulty = leg == faults.stop_arm_in_leg && ++starts == faults.stop_arm_at_start;
      stop_in_frames = faulty ? 3 : -1;
    };
    io.wait = [&](double dt) {
      if (stop_in_frames >= 0 && cell.arm().moving() && stop_in_frames-- == 0)
        cell.arm().stop("injected fault: the arm stopped");
      cell.advance(dt);
    };
  }
  io.mount_z_origin_um = kit.mount_z_origin_um + faults.mount_z_error_um;
  if (focus) io.focus = focus_step(rig, cell);
  AssemblyRun run;
  run.start_um = {part.x_um, part.y_um};
  run.start_angle_deg = part.angle_deg;
  run.goal = goal;
  run.task = control::assemble(tracker, tg, goal, rig.rig.reference_camera(), io, opt);
  const sim::PlacedPart& now = cell.world().scene().parts.at(0);
  run.end_um = {now.x_um, now.y_um};
  run.truth_error_um = cv::norm(run.end_um - goal.center_um);
  run.truth_angle_error_deg = std::abs(std::remainder(now.angle_deg - goal.angle_deg, 360.0));
  for (const sim::GripEvent& e : cell.events())
    run.grip_events.push_back(sim::to_string(e.kind) + (e.detail.empty() ? "" : " (" + e.detail + ")"));
  return run;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void summarise(AssemblyRunsResult& r) {
  std::vector<double> place, angle, cycle;
  for (const AssemblyRun& run : r.list) {
    if (!run.task.succeeded) continue;
    place.push_back(run.truth_error_um), angle.push_back(run.truth_angle_error_deg), cycle.push_back(run.task.time_s);
    if (run.truth_error_um <= kPlacementGoalUm && run.truth_angle_error_deg <= kAngleGoalDeg) ++r.succeeded;
  }
  if (place.empty()) return;
  r.placement_median_um = median(place), r.placement_max_um = *std::max_element(place.begin(), place.end());
  r.angle_median_deg = median(angle), r.angle_max_deg = *std::max_element(angle.begin(), angle.end());
  r.cycle_median_s = median(cycle), r.cycle_max_s = *std::max_element(cycle.begin(), cycle.end());
}

}  // namespace

std::vector<control::JawModelsAtHeight> teach_jaw_sets(const ExperimentRig& rig, const sim::Gripper& gripper,
                                                       const sim::PartSpec& part) {
  const cv::Point2d c = optical_centre(rig);
  const double look_z_um = has_defocus(rig) ? part.height_um : 0.0;
  // The jaws taught under the high zoom (every view then gets a model of each jaw).
  sim::Gripper taught = gripper;
  taught.x_um = c.x + 300, taught.y_um = c.y;
  // At the heights they work at over the plate, with the stage's z where the part is looked at: the grip's,
  // the safe height (650 um) and midway. Their blur differs by 1-2 px between the two (the realistic rig's
  // mid and high zooms), which one model does not match at both.
  const double grip_um = (part.lead_height_fraction + 1) * part.height_um / 2;
  std::vector<control::JawModelsAtHeight> sets;
  for (const double over_plate_um : {grip_um, (grip_um + 650) / 2, 650.0}) {
    taught.z_um = over_plate_um - look_z_um;
    std::vector<track::TargetModel> jaws = teach_jaws(rig, taught);
    sets.push_back({taught.z_um, jaws[0], jaws[1]});
  }
  return sets;
}

bool has_depth_of_field(const ExperimentRig& rig) { return has_defocus(rig); }

AssemblyRunsResult run_assembly(const ExperimentRig& rig, const AssemblyRunsOptions& o) {
  if (o.runs < 1) throw InputError("assembly: runs must be at least 1");
  const AssemblyKit kit = make_kit(rig);
  AssemblyRunsResult r;
  r.rig = rig.rig.name;
  r.mount_z_origin_um = kit.mount_z_origin_um;
  const cv::Point2d c = optical_centre(rig);
  std::mt19937_64 rng(rig.seed * 7919 + 17);
  // Parts anywhere the low zoom sees whole and the stage can centre; goals anywhere the stage can bring under
  // the high zoom; both at any angle.
  std::uniform_real_distribution<double> sx(-1500, 1500), sy(-900, 1500), goal(-2200, 2200), angle(-180, 180),
      wrist(-1, 1);
  for (int i = 0; i < o.runs; ++i) {
    const sim::PlacedPart part = ic_part(7, {c.x + sx(rng), c.y + sy(rng)}, angle(rng));
    control::AssemblyGoal g;
    g.center_um = {goal(rng), goal(rng)};
    g.angle_deg = angle(rng);
    AssemblyRun run = assemble_once(rig, kit, part, g, wrist(rng), o.task, o.faults);
    run.run = i;
    r.list.push_back(std::move(run));
    ++r.runs;
    if (o.progress) o.progress(i + 1, o.runs);
  }
  summarise(r);
  return r;
}

}  // namespace multiscope::experiments
