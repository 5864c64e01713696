#include "multiscope/control/assembly_task.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/control/assembly_run.h"

namespace multiscope::control {

namespace detail {

template <class T>
bool AssemblyRun::wait_for(std::future<T>& f, T& out) {
  for (double waited = 0; !ready(f); waited += opt_.frame_interval_s) {
    if (waited > opt_.leg_timeout_s) {
      io_.manipulator->stop("assembly: a move did not end within the leg's timeout");
      io_.wait(0);
    }
    frame();
  }
  out = f.get();
  return out.status == stage::MoveStatus::done;
}

bool AssemblyRun::move_arm(double dx, double dy, double z, std::string& why) {
  const stage::StagePosition a = io_.manipulator->position();
  stage::MoveRequest r;
  r.target = {a.x_um + dx, a.y_um + dy, z};
  r.timeout_s = opt_.leg_timeout_s;
  std::future<stage::MoveResult> f = io_.manipulator->move_to(r);
  stage::MoveResult out;
  if (wait_for(f, out)) return true;
  why = "the arm's move " + stage::to_string(out.status) + ": " + out.reason;
  return false;
}

// Corrections from the views until the tip is within tol and the jaws' angle within the wrist tolerance.
bool AssemblyRun::correct_xy(const Waypoint& wp, double tol_um, std::string& why) {
  const bool fine = tol_um <= opt_.fine_tolerance_um;
  for (int k = 0; k <= opt_.max_corrections; ++k) {
    const cv::Point2d tip = measured_tip(fine ? opt_.fine_settle_frames : opt_.settle_frames);
    if (!std::isfinite(tip.x)) return why = "the jaws are not tracked", false;
    // Holding the part at the goal, the tips go where the part's centre lands on it at the jaws' measured
    // angle: the wrist's own error then turns the part about its centre instead of shifting it.
    const cv::Point2d target =
        holding_at_goal_ ? goal_.center_um + along(measured_angle_deg_) * grip_depth_um_ : wp.tip_um;
    const cv::Point2d err = target + stage_xy() - tip;
    // The jaws' angle to the fine tolerance at the part, where the high zoom sees both jaws; in the open to 1 deg.
    const double turn = wrap180(wp.wrist_deg - measured_angle_deg_);
    const double turn_tol = fine ? opt_.wrist_tolerance_deg : opt_.coarse_wrist_tolerance_deg;
    if (cv::norm(err) <= tol_um && std::abs(turn) <= turn_tol) return true;
    if (std::abs(turn) > opt_.max_wrist_correction_deg)
      return why = "the jaws' measured angle is " + std::to_string(turn) + " deg off the leg's: they are lost", false;
    if (std::abs(turn) > turn_tol) {
      std::future<stage::WristResult> f =
          io_.manipulator->turn_wrist({io_.manipulator->wrist_angle_deg() + turn, 0, opt_.leg_timeout_s});
      stage::WristResult w;
      if (!wait_for(f, w)) return why = "the wrist " + stage::to_string(w.status) + ": " + w.reason, false;
      continue;  // turning moved the tip: measure again
    }
    if (!move_arm(err.x, err.y, io_.manipulator->position().z_um, why)) return false;
  }
  why = "the jaws' tip stayed more than " + std::to_string(tol_um) + " um from the waypoint";
  return false;
}

// Up first when rising; across, then down when descending; the tip corrected across at the end height.
bool AssemblyRun::arm_to(const Waypoint& wp, double tol_um, std::string& why) {
  // The wrist's reading is not the jaws' world angle: turned by the offset the views measure.
  const double reading = wp.wrist_deg - wrist_offset_deg();
  std::future<stage::WristResult> turn = io_.manipulator->turn_wrist({reading, 0, opt_.leg_timeout_s});
  const double z_now = io_.manipulator->position().z_um;
  const double z = wp.height_um - io_.mount_z_origin_um - io_.stage->position().z_um;
  if (z > z_now && !move_arm(0, 0, z, why)) return false;
  stage::WristResult w;
  if (!wait_for(turn, w)) return why = "the wrist " + stage::to_string(w.status) + ": " + w.reason, false;
  if (!correct_xy(wp, tol_um, why)) return false;
  if (z >= z_now) return true;
  return move_arm(0, 0, z, why) && correct_xy(wp, tol_um, why);
}

PartFootprint AssemblyRun::footprint(int target) const {
  const track::TargetState& s = last_.targets.at(size_t(target));
  PartFootprint p = tg_.shape;
  p.name = s.name;
  p.center_um = s.um - stage_xy();  // plate coordinates
  p.angle_deg = s.angle_deg;
  return p;
}

bool AssemblyRun::set_jaws(double width_um, stage::JawResult& out, std::string& why) {
  std::future<stage::JawResult> f = io_.manipulator->set_jaws({width_um, 0, opt_.leg_timeout_s});
  if (wait_for(f, out)) return true;
  why = "the jaws " + stage::to_string(out.status) + ": " + out.reason;
  return false;
}

bool AssemblyRun::centre_and_focus(std::string& why) {
  // The arm holds still while the stage brings the part under the high zoom: a jaw the passing parts hide is
  // taken back only where it is, at its angle.
  ServoIO sio;
  sio.capture = [this] {  // before each of the servo's frames
    for (const int jaw : {tg_.plus_jaw, tg_.minus_jaw}) tracker_.hint_where_it_is(jaw, opt_.jaw_hint_radius_um);
    return io_.capture();
  };
  sio.wait = io_.wait;
  sio.stage = io_.stage;
  sio.frame_stage = io_.frame_stage;
  const ServoResult r = center_target(tracker_, tg_.part, high_, sio, opt_.centre);
  t_ = r.time_s + opt_.frame_interval_s;
  if (!r.succeeded) return why = "selective field of view: " + r.reason, false;
  double focus_s = 0;
  frame();
  if (io_.focus && !io_.focus(last_.targets.at(size_t(tg_.part)), why, focus_s)) return why = "focus: " + why, false;
  t_ += focus_s;
  for (int i = 0; i < opt_.settle_frames; ++i) frame();
  if (!last_.targets.at(size_t(tg_.part)).tracked) return why = "the part is not tracked after focus", false;
  return true;
}

bool AssemblyRun::check(Precondition p, std::string& why) {
  switch (p) {
    case Precondition::aligned: {
      const track::TargetState& part = last_.targets.at(size_t(part_id_));
      if (!part.tracked) return why = "the part is not tracked", false;
      const double off = wrap90(est_.angle_deg - part.angle_deg);
      if (std::abs(off) > opt_.align_tolerance_deg)
        return why = "the jaws are " + std::to_string(off) + " deg off the part's angle", false;
      return true;
    }
    case Precondition::at_height:
      return at_height_ || (why = "not at the leg's height", false);
    case Precondition::gripped:
      return gripped_ || (why = "the part is not gripped", false);
    case Precondition::lifted:
      return lifted_ || (why = "the part is not lifted", false);
    case Precondition::released:
      return released_ || (why = "the part is not released", false);
    case Precondition::none:
      break;
  }
  return true;
}

// The part where the plan has it, against where the tracker sees it now: a jaw may have pushed it.
bool AssemblyRun::part_still_there(std::string& why) {
  const track::TargetState& s = last_.targets.at(size_t(part_id_));
  const double moved = cv::norm(s.um - stage_xy() - part_plate_.center_um);
  if (s.tracked && moved <= opt_.moved_tolerance_um) return true;
  why = s.tracked ? "the part was pushed " + std::to_string(moved) + " um" : "the part is no longer seen";
  return false;
}

// How far behind the tips the part's centre sits, measured with the jaws open around it: closing centres it
// across the jaws but does not move it along them. The tip's own bias, the same in the jaws' frame at the grip
// and at the goal, then cancels out of the placement.
bool AssemblyRun::measure_grip_depth(std::string& why) {
  double sum = 0;
  int n = 0;
  for (int i = 0; i < opt_.settle_frames; ++i) {
    frame();
    const track::TargetState& p = last_.targets.at(size_t(part_id_));
    if (p.tracked && est_.jaws_seen == 2) sum += (est_.tip_um - p.um).dot(along(est_.angle_deg)), ++n;
  }
  if (n == 0) return why = "the part and the jaws are not both seen at the grip", false;
  grip_depth_um_ = sum / n;
  return at_height_ = true;
}

bool AssemblyRun::close_on_part(const PlanLeg& l, const AssemblyPlan& plan, std::string& why) {
  stage::JawResult j;
  if (!set_jaws(l.to.jaw_width_um, j, why)) return false;
  if (!j.blocked) return why = "the grip missed: the jaws closed to " + std::to_string(j.width_um) + " um", false;
  if (std::abs(j.width_um - plan.grip_width_um) > opt_.grip_tolerance_um)
    return why = "the jaws stopped at " + std::to_string(j.width_um) + " um, not on the part's " +
                 std::to_string(plan.grip_width_um) + " um",
           false;
  return gripped_ = true;
}

// The stage brings the goal under the high zoom; a part left on the plate moves with it, a held one does not.
bool AssemblyRun::travel(const PlanLeg& l, const AssemblyGoal& goal, std::string& why) {
  const geometry::ViewGeometry& v = tracker_.views().at(size_t(high_));
  const cv::Point2d centre = v.to_um({(v.size_px.width - 1) / 2.0, (v.size_px.height - 1) / 2.0});
  const stage::StagePosition s = io_.stage->position();
  stage::MoveRequest r;
  r.target = {centre.x - goal.center_um.x, centre.y - goal.center_um.y, s.z_um};
  r.timeout_s = opt_.leg_timeout_s;
  std::future<stage::MoveResult> f = io_.stage->move_to(r);
  stage::MoveResult out;
  if (!wait_for(f, out)) return why = "the stage's move " + stage::to_string(out.status) + ": " + out.reason, false;
  for (int i = 0; i < opt_.settle_frames; ++i) frame();
  const track::TargetState& p = last_.targets.at(size_t(part_id_));
  if (p.tracked && cv::norm(p.um - stage_xy() - part_plate_.center_um) < 2 * opt_.moved_tolerance_um)
    return why = "the part slipped out of the jaws: it stayed on the plate", false;
  return arm_to(l.to, opt_.coarse_tolerance_um, why);
}

bool AssemblyRun::leg(const PlanLeg& l, const AssemblyPlan& plan, const AssemblyGoal& goal, std::string& why) {
  const double tol = l.fine ? opt_.fine_tolerance_um : opt_.coarse_tolerance_um;
  stage::JawResult j;
  if (l.name == "approach") return set_jaws(l.to.jaw_width_um, j, why) && arm_to(l.to, tol, why);
  if (l.name == "descend") return arm_to(l.to, tol, why) && part_still_there(why) && measure_grip_depth(why);
  if (l.name == "close") return close_on_part(l, plan, why);
  if (l.name == "lift") return arm_to(l.to, tol, why) && (lifted_ = true);
  // At the goal the tips go where the part's centre, as it sits in the jaws, lands on the goal.
  PlanLeg at_goal = l;
  at_goal.to.tip_um = goal.center_um + along(l.to.wrist_deg) * grip_depth_um_;
  holding_at_goal_ = gripped_ && (l.name == "travel" || l.name == "lower");
  if (l.name == "travel") return travel(at_goal, goal, why);
  if (l.name == "lower") return (at_height_ = false, arm_to(at_goal.to, tol, why)) && (at_height_ = true);
  if (l.name == "release") return set_jaws(l.to.jaw_width_um, j, why) && (released_ = true, gripped_ = false, true);
  if (l.name == "retract") return arm_to(at_goal.to, tol, why);
  return why = "no such leg: " + l.name, false;
}

void AssemblyRun::abort_safely(const AssemblyPlan& plan) {
  io_.manipulator->stop("assembly aborted");
  if (gripped_) put_down(plan);
  const double z = plan.legs.front().to.height_um - io_.mount_z_origin_um - io_.stage->position().z_um;
  std::string ignored;
  if (z > io_.manipulator->position().z_um) move_arm(0, 0, z, ignored);
}

// Aborted with the part in the jaws: over a place the plan knows is clear (the goal, or where the part was
// picked from) it is lowered straight down to the plate and let go; anywhere else it stays in the jaws, lifted.
void AssemblyRun::put_down(const AssemblyPlan& plan) {
  const auto leg_named = [&](const char* name) {
    return std::find_if(plan.legs.begin(), plan.legs.end(), [&](const PlanLeg& l) { return l.name == name; });
  };
  const auto lower = leg_named("lower"), release = leg_named("release");
  if (lower == plan.legs.end() || release == plan.legs.end()) return;
  const double started = t_;
  frame();
  const cv::Point2d at = est_.tip_um - stage_xy() - along(est_.angle_deg) * grip_depth_um_;  // the part's centre
  const double near = 2 * opt_.moved_tolerance_um;
  const char* where = !est_.tracked                                  ? nullptr
                      : cv::norm(at - goal_.center_um) <= near       ? "over the goal"
                      : cv::norm(at - part_plate_.center_um) <= near ? "where it was picked from"
                                                                     : nullptr;
  if (!where) {
    res_.reason += "; the part stays in the jaws: it is not over a place known to be clear";
    return;
  }
  std::string why;
  stage::JawResult j;
  const double z = lower->to.height_um - io_.mount_z_origin_um - io_.stage->position().z_um;
  const bool ok = move_arm(0, 0, z, why) && set_jaws(release->to.jaw_width_um, j, why);
  if (ok) gripped_ = false, released_ = true;
  res_.legs.push_back({"put_down", t_ - started, ok, ok ? "" : why});
  if (io_.leg_ended) io_.leg_ended(res_.legs.back());
  res_.reason +=
      ok ? std::string("; the part was put down ") + where + " and let go" : "; putting the part down failed: " + why;
}

// The part's own target where it tracks the part near the goal (it follows it through the hold, or takes it
// back from the low zoom); otherwise a new one acquired around the goal.
void AssemblyRun::place_check(const AssemblyGoal& goal) {
  for (int i = 0; i < opt_.settle_frames; ++i) frame();
  const track::TargetState& own = last_.targets.at(size_t(part_id_));
  const bool near_goal = own.tracked && cv::norm(own.um - stage_xy() - goal.center_um) <= opt_.find_radius_um;
  const int id =
      near_goal ? part_id_ : tracker_.add_target_near(tg_.part_model, goal.center_um + stage_xy(), opt_.find_radius_um);
  part_id_ = id;
  cv::Point2d sum(0, 0);
  double angle = 0;
  int n = 0;
  for (int i = 0; i < opt_.settle_frames + 10 && n < opt_.settle_frames; ++i) {
    frame();
    const track::TargetState& s = last_.targets.at(size_t(id));
    if (s.tracked) sum += s.um - stage_xy(), angle += wrap180(s.angle_deg - goal.angle_deg), ++n;
  }
  if (n == 0) return;
  res_.placed_plate_um = sum * (1.0 / n);
  res_.placed_angle_deg = goal.angle_deg + angle / n;
  res_.placement_error_um = cv::norm(res_.placed_plate_um - goal.center_um);
  res_.angle_error_deg = std::abs(angle / n);
}

// A re-placement that failed before the jaws closed on the part left the part where the last placement put
// it: found there again, not moved, that placement stands.
bool AssemblyRun::placement_stands(const AssemblyGoal& goal, const AssemblyResult& before) {
  for (size_t i = before.legs.size(); i < res_.legs.size(); ++i)
    if (res_.legs[i].name == "close") return false;
  res_.placement_error_um = NAN;
  place_check(goal);
  if (!std::isfinite(res_.placement_error_um) ||
      cv::norm(res_.placed_plate_um - before.placed_plate_um) > opt_.moved_tolerance_um)
    return res_.placement_error_um = NAN, false;
  res_.reason = "re-placement: " + res_.reason + "; the placement before it stands";
  res_.failed_leg.clear();
  return true;
}

bool AssemblyRun::report(const std::string& name, double started, bool ok, const std::string& why) {
  res_.legs.push_back({name, t_ - started, ok, ok ? "" : why});
  if (io_.leg_ended) io_.leg_ended(res_.legs.back());
  if (!ok) res_.reason = name + ": " + why, res_.failed_leg = name;
  return ok;
}

// One pick and place of the part where the tracker has it to `aim`: plan, then every leg in turn.
bool AssemblyRun::pick_and_place(const AssemblyGoal& aim) {
  std::string why;
  goal_ = aim;
  gripped_ = released_ = lifted_ = at_height_ = false;
  part_plate_ = footprint(part_id_);
  grip_depth_um_ = opt_.reach.grip_depth_um;
  std::vector<PartFootprint> others;
  for (int o : tg_.others)
    if (last_.targets.at(size_t(o)).tracked) others.push_back(footprint(o));
  const double jaws_deg = io_.manipulator->wrist_angle_deg() + wrist_offset_deg();
  const AssemblyPlan plan = plan_assembly(part_plate_, aim, jaws_deg, others, opt_.reach);
  if (!report("plan", t_, plan.ok, plan.why)) return false;
  for (const PlanLeg& l : plan.legs) res_.planned_path.emplace_back(l.to.tip_um.x, l.to.tip_um.y, l.to.height_um);
  if (io_.planned) io_.planned(res_.planned_path);
  for (const PlanLeg& l : plan.legs) {
    const double started = t_;
    if (io_.leg_started) io_.leg_started(l.name);
    const bool ok = check(l.precondition, why) && leg(l, plan, aim, why);
    if (!report(l.name, started, ok, why)) return abort_safely(plan), false;
  }
  return true;
}

AssemblyResult AssemblyRun::run(const AssemblyGoal& goal) {
  std::string why;
  part_id_ = tg_.part;
  if (io_.leg_started) io_.leg_started("centre");
  if (!report("centre", 0, centre_and_focus(why), why)) return res_.time_s = t_, res_;
  if (!report("jaws", t_, std::isfinite(measured_tip(opt_.settle_frames).x), "the jaws are not tracked"))
    return res_.time_s = t_, res_;
  // Placed off the goal, the part is picked again and aimed as far to the other side: what put it off (the
  // jaws' bias where it was placed) puts it off again by as much.
  AssemblyGoal aim = goal;
  for (int attempt = 0;; ++attempt) {
    const AssemblyResult before = res_;
    if (!pick_and_place(aim)) {
      if (attempt == 0 || !placement_stands(goal, before)) return res_.time_s = t_, res_;
      break;
    }
    place_check(goal);
    if (!std::isfinite(res_.placement_error_um)) break;
    const bool off = res_.placement_error_um > opt_.replace_above_um || res_.angle_error_deg > opt_.replace_above_deg;
    if (!off || attempt >= opt_.max_replacements) break;
    aim.center_um += goal.center_um - res_.placed_plate_um;
    aim.angle_deg += wrap180(goal.angle_deg - res_.placed_angle_deg);
    ++res_.replacements;
  }
  res_.time_s = t_;
  res_.succeeded = std::isfinite(res_.placement_error_um);
  if (!res_.succeeded) res_.reason = "verify: the placed part is not found near the goal", res_.failed_leg = "verify";
  return res_;
}

}  // namespace detail

AssemblyResult assemble(track::MultiViewTracker& tracker, const AssemblyTargets& targets, const AssemblyGoal& goal,
                        int high_view, AssemblyIO& io, const AssemblyOptions& options) {
  if (!io.capture || !io.wait || !io.stage || !io.manipulator)
    throw InputError("assembly: cameras, wait, stage and manipulator are all required");
  detail::AssemblyRun run(tracker, targets, high_view, io, options);
  return run.run(goal);
}

}  // namespace multiscope::control
