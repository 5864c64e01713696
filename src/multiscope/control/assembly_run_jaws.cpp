#include <cmath>

#include "multiscope/control/assembly_run.h"

namespace multiscope::control::detail {

void AssemblyRun::frame() {
  const double jaw_z_um = io_.mount_z_origin_um + io_.manipulator->position().z_um;
  choose_jaw_models(jaw_z_um);
  last_ = tracker_.update(io_.capture(), t_);
  drop_mismatched_jaw();
  est_ = path_.update(t_, last_.targets.at(size_t(tg_.plus_jaw)), last_.targets.at(size_t(tg_.minus_jaw)), jaw_z_um);
  hint_lost_jaw();
  const cv::Point2d s = stage_xy();
  if (est_.tracked) {
    res_.executed_path.emplace_back(est_.tip_um.x - s.x, est_.tip_um.y - s.y, jaw_height_um());
    if (io_.tip_seen) io_.tip_seen(res_.executed_path.back());
  }
  io_.wait(opt_.frame_interval_s);
  t_ += opt_.frame_interval_s;
}

void AssemblyRun::choose_jaw_models(double jaw_z_um) {
  if (tg_.jaw_models.empty()) return;
  size_t best = 0;
  for (size_t i = 1; i < tg_.jaw_models.size(); ++i)
    if (std::abs(tg_.jaw_models[i].z_um - jaw_z_um) < std::abs(tg_.jaw_models[best].z_um - jaw_z_um)) best = i;
  if (int(best) == jaw_models_in_use_) return;
  tracker_.replace_model(tg_.plus_jaw, tg_.jaw_models[best].plus);
  tracker_.replace_model(tg_.minus_jaw, tg_.jaw_models[best].minus);
  jaw_models_in_use_ = int(best);
}

// Both jaws tracked must lie one opening apart, side by side and parallel. A jaw model that slid onto
// something else (an edge of the gripper, a part, the other jaw turned half a turn) breaks that: the jaw
// further from where the arm's moves since the last good sight put it is the wrong one.
void AssemblyRun::drop_mismatched_jaw() {
  track::TargetState& plus = last_.targets.at(size_t(tg_.plus_jaw));
  track::TargetState& minus = last_.targets.at(size_t(tg_.minus_jaw));
  if (!plus.tracked || !minus.tracked || !fix_.valid) return;
  const double width = io_.manipulator->jaw_width_um();
  const cv::Point2d d = plus.um - minus.um, n = track::jaw_normal(plus.angle_deg);
  const double across = d.dot(n), lengthwise = d.dot(along(plus.angle_deg));
  if (std::abs(wrap180(plus.angle_deg - minus.angle_deg)) <= opt_.jaw_mismatch_deg &&
      std::abs(across - width) <= opt_.jaw_mismatch_um && std::abs(lengthwise) <= opt_.jaw_mismatch_um)
    return;
  const stage::StagePosition arm = io_.manipulator->position();
  const double angle = fix_.angle_deg + (io_.manipulator->wrist_angle_deg() - fix_.wrist_deg);
  const cv::Point2d tip = fix_.tip_um + cv::Point2d(arm.x_um - fix_.arm.x_um, arm.y_um - fix_.arm.y_um);
  const cv::Point2d half = track::jaw_normal(angle) * (width / 2);
  const bool plus_wrong = cv::norm(plus.um - (tip + half)) > cv::norm(minus.um - (tip - half));
  track::TargetState& right = plus_wrong ? minus : plus;
  const cv::Point2d other = right.um + track::jaw_normal(right.angle_deg) * (plus_wrong ? width : -width);
  tracker_.reacquire(plus_wrong ? tg_.plus_jaw : tg_.minus_jaw, other, opt_.jaw_hint_radius_um, right.angle_deg);
  (plus_wrong ? plus : minus).tracked = false;
}

// A jaw lost (passing over a part, say) is taken back only where it must be: one opening across from the
// other jaw's corner when that one is seen, else where the arm's own moves since the last sight of both put it.
void AssemblyRun::hint_lost_jaw() {
  const track::TargetState& plus = last_.targets.at(size_t(tg_.plus_jaw));
  const track::TargetState& minus = last_.targets.at(size_t(tg_.minus_jaw));
  const stage::StagePosition arm = io_.manipulator->position();
  if (plus.tracked && minus.tracked) {
    fix_ = Fix{est_.tip_um,
               est_.angle_deg,
               est_.opening_um,
               arm,
               io_.manipulator->wrist_angle_deg(),
               io_.manipulator->jaw_width_um(),
               true};
    return;
  }
  if (!fix_.valid) return;
  const double angle = fix_.angle_deg + (io_.manipulator->wrist_angle_deg() - fix_.wrist_deg);
  // Opened or closed since: the jaws lie as much further apart or nearer (a jaw lost while closing fast).
  const double opening = fix_.opening_um + (io_.manipulator->jaw_width_um() - fix_.jaw_width_um);
  const cv::Point2d across = track::jaw_normal(angle) * (opening / 2);
  cv::Point2d tip = fix_.tip_um + cv::Point2d(arm.x_um - fix_.arm.x_um, arm.y_um - fix_.arm.y_um);
  double jaw_angle = angle;  // the jaws are parallel: a lost one lies at the other's angle
  if (plus.tracked) tip = plus.um - across, jaw_angle = plus.angle_deg;
  if (minus.tracked) tip = minus.um + across, jaw_angle = minus.angle_deg;
  if (!plus.tracked) tracker_.hint(tg_.plus_jaw, tip + across, opt_.jaw_hint_radius_um, jaw_angle);
  if (!minus.tracked) tracker_.hint(tg_.minus_jaw, tip - across, opt_.jaw_hint_radius_um, jaw_angle);
}

cv::Point2d AssemblyRun::measured_tip(int frames) {
  cv::Point2d sum(0, 0);
  double turn = 0;
  int n = 0;
  // A jaw lost on the way (it passed over a part) is taken back by the tracker within a few frames.
  for (int i = 0; i < frames + 15 && n < frames; ++i) {
    frame();
    if (est_.jaws_seen != 2) continue;
    const double off = wrap180(est_.angle_deg - io_.manipulator->wrist_angle_deg());
    sum += est_.tip_um, turn += off, ++n;
    offset_sum_deg_ += off, ++offset_n_;
  }
  measured_angle_deg_ = n ? io_.manipulator->wrist_angle_deg() + turn / n : NAN;
  return n ? sum * (1.0 / n) : cv::Point2d(NAN, NAN);
}

}  // namespace multiscope::control::detail
