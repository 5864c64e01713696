#include "multiscope/stage/simulated_manipulator.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::stage {

StageTravel SimulatedManipulator::default_travel() {
  StageTravel t;
  t.x_min_um = t.y_min_um = -2000;
  t.x_max_um = t.y_max_um = 2000;
  t.z_min_um = 0;
  t.z_max_um = 3000;
  t.max_speed_um_s = 1000;
  return t;
}

SimulatedManipulator::SimulatedManipulator(StageTravel travel, JawLimits jaws, StageDynamics dynamics,
                                           StagePosition start, double start_width_um, WristLimits wrist)
    : arm_(travel, dynamics, start), jaw_limits_(jaws), wrist_limits_(wrist), width_um_(start_width_um) {
  if (!(jaws.min_width_um >= 0 && jaws.max_width_um > jaws.min_width_um && jaws.max_speed_um_s > 0))
    throw InputError("manipulator: jaw limits need 0 <= min < max width and a positive speed");
  if (!(start_width_um >= jaws.min_width_um && start_width_um <= jaws.max_width_um))
    throw InputError("manipulator: the jaws' starting width is outside their limits");
  if (!(wrist.min_deg <= 0 && wrist.max_deg >= 0 && wrist.max_speed_deg_s > 0))
    throw InputError("manipulator: wrist limits need min <= 0 <= max and a positive speed");
}

std::future<JawResult> SimulatedManipulator::set_jaws(const JawRequest& request) {
  std::lock_guard<std::mutex> lock(mu_);
  JawRequest r = request;
  if (r.speed_um_s == 0) r.speed_um_s = jaw_limits_.max_speed_um_s;
  const std::string why = jaw_refusal_reason(jaw_limits_, r);
  if (!why.empty()) {
    std::promise<JawResult> p;
    p.set_value({MoveStatus::refused, why, width_um_, false, 0});
    return p.get_future();
  }
  const double now = arm_.clock_s();
  if (jaw_move_) finish_jaws(MoveStatus::stopped, "superseded by a new jaw command", false, now);
  jaw_move_ = JawMove{r, {}, now};
  return jaw_move_->done.get_future();
}

std::future<WristResult> SimulatedManipulator::turn_wrist(const WristRequest& request) {
  std::lock_guard<std::mutex> lock(mu_);
  WristRequest r = request;
  if (r.speed_deg_s == 0) r.speed_deg_s = wrist_limits_.max_speed_deg_s;
  const std::string why = wrist_refusal_reason(wrist_limits_, r);
  if (!why.empty()) {
    std::promise<WristResult> p;
    p.set_value({MoveStatus::refused, why, angle_deg_, 0});
    return p.get_future();
  }
  const double now = arm_.clock_s();
  if (wrist_move_) finish_wrist(MoveStatus::stopped, "superseded by a new wrist command", now);
  wrist_move_ = WristMove{r, {}, now};
  return wrist_move_->done.get_future();
}

void SimulatedManipulator::stop(const std::string& why) {
  arm_.stop(why);
  std::lock_guard<std::mutex> lock(mu_);
  if (jaw_move_) finish_jaws(MoveStatus::stopped, why, false, arm_.clock_s());
  if (wrist_move_) finish_wrist(MoveStatus::stopped, why, arm_.clock_s());
}

double SimulatedManipulator::wrist_angle_deg() const {
  std::lock_guard<std::mutex> lock(mu_);
  return angle_deg_;
}

bool SimulatedManipulator::wrist_moving() const {
  std::lock_guard<std::mutex> lock(mu_);
  return wrist_move_.has_value();
}

double SimulatedManipulator::jaw_width_um() const {
  std::lock_guard<std::mutex> lock(mu_);
  return width_um_;
}

bool SimulatedManipulator::jaws_moving() const {
  std::lock_guard<std::mutex> lock(mu_);
  return jaw_move_.has_value();
}

void SimulatedManipulator::set_contact(JawContactFn contact) {
  std::lock_guard<std::mutex> lock(mu_);
  contact_ = std::move(contact);
}

void SimulatedManipulator::advance(double dt_s) {
  if (!(dt_s >= 0)) throw InputError("manipulator: time step must be non-negative");
  // In the arm's 1 ms steps, so that the jaws meet a part where the arm is then.
  while (dt_s > 0) {
    const double h = std::min(dt_s, 1e-3);
    arm_.advance(h);
    std::lock_guard<std::mutex> lock(mu_);
    step_jaws(h, arm_.clock_s());
    step_wrist(h, arm_.clock_s());
    dt_s -= h;
  }
}

void SimulatedManipulator::finish_jaws(MoveStatus s, const std::string& why, bool blocked, double clock_s) {
  jaw_move_->done.set_value({s, why, width_um_, blocked, clock_s - jaw_move_->started_s});
  jaw_move_.reset();
}

void SimulatedManipulator::step_jaws(double dt, double clock_s) {
  if (!jaw_move_) return;
  const JawRequest& r = jaw_move_->request;
  if (clock_s - jaw_move_->started_s > r.timeout_s)
    return finish_jaws(MoveStatus::timed_out, "jaws not there within " + std::to_string(r.timeout_s) + " s", false,
                       clock_s);
  const double step = r.speed_um_s * dt, want = r.width_um;
  const double part = contact_ ? contact_(arm_.position()) : 0;
  if (want < width_um_ && part > 0 && want < part && width_um_ >= part && width_um_ - step <= part) {
    width_um_ = std::max(part, want);  // the jaws close on the part and stop there
    return finish_jaws(MoveStatus::done, "", true, clock_s);
  }
  width_um_ = want > width_um_ ? std::min(want, width_um_ + step) : std::max(want, width_um_ - step);
  if (width_um_ == want) finish_jaws(MoveStatus::done, "", false, clock_s);
}

void SimulatedManipulator::finish_wrist(MoveStatus s, const std::string& why, double clock_s) {
  wrist_move_->done.set_value({s, why, angle_deg_, clock_s - wrist_move_->started_s});
  wrist_move_.reset();
}

void SimulatedManipulator::step_wrist(double dt, double clock_s) {
  if (!wrist_move_) return;
  const WristRequest& r = wrist_move_->request;
  if (clock_s - wrist_move_->started_s > r.timeout_s)
    return finish_wrist(MoveStatus::timed_out, "wrist not there within " + std::to_string(r.timeout_s) + " s", clock_s);
  const double step = r.speed_deg_s * dt, want = r.angle_deg;
  angle_deg_ = want > angle_deg_ ? std::min(want, angle_deg_ + step) : std::max(want, angle_deg_ - step);
  if (angle_deg_ == want) finish_wrist(MoveStatus::done, "", clock_s);
}

}  // namespace multiscope::stage
