#include "multiscope/stage/simulated_stage.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::stage {

namespace {
std::future<MoveResult> ready(MoveResult r) {
  std::promise<MoveResult> p;
  p.set_value(std::move(r));
  return p.get_future();
}
}  // namespace

SimulatedStage::SimulatedStage(StageTravel limits, StageDynamics dynamics, StagePosition start)
    : limits_(limits), dyn_(dynamics), pos_(start), velocity_um_s_(limits.max_speed_um_s) {}

std::future<MoveResult> SimulatedStage::move_to(const MoveRequest& request) {
  std::lock_guard<std::mutex> lock(mu_);
  MoveRequest r = request;
  if (r.speed_um_s == 0) r.speed_um_s = velocity_um_s_;
  const std::string why = refusal_reason(limits_, r);
  if (!why.empty()) return ready({MoveStatus::refused, why, pos_, 0});
  if (move_) finish(MoveStatus::stopped, "superseded by a new move");
  // Built whole, not emplace()d: clang takes Move (a nested class with member
  // initialisers) for not default-constructible inside std::optional.
  move_ = Move{r, {}, clock_s_, 0};
  return move_->done.get_future();
}

std::future<MoveResult> SimulatedStage::home() {
  MoveRequest r;
  r.target = {0, 0, limits_.z_min_um};
  return move_to(r);
}

void SimulatedStage::stop(const std::string& why) {
  std::lock_guard<std::mutex> lock(mu_);
  vx_ = vy_ = vz_ = 0;
  if (move_) finish(MoveStatus::stopped, why);
}

void SimulatedStage::set_velocity(double um_s) {
  check_velocity(limits_, um_s);
  std::lock_guard<std::mutex> lock(mu_);
  velocity_um_s_ = um_s;
}

double SimulatedStage::velocity() const {
  std::lock_guard<std::mutex> lock(mu_);
  return velocity_um_s_;
}

StagePosition SimulatedStage::position() const {
  std::lock_guard<std::mutex> lock(mu_);
  return pos_;
}

bool SimulatedStage::moving() const {
  std::lock_guard<std::mutex> lock(mu_);
  return move_.has_value();
}

double SimulatedStage::clock_s() const {
  std::lock_guard<std::mutex> lock(mu_);
  return clock_s_;
}

void SimulatedStage::advance(double dt_s) {
  if (!(dt_s >= 0)) throw InputError("stage: time step must be non-negative");
  std::lock_guard<std::mutex> lock(mu_);
  while (dt_s > 0) {
    const double h = std::min(dt_s, 1e-3);
    step(h);
    dt_s -= h;
  }
}

void SimulatedStage::finish(MoveStatus s, const std::string& why) {
  MoveResult r{s, why, pos_, clock_s_ - move_->started_s};
  move_->done.set_value(r);
  move_.reset();
}

void SimulatedStage::step(double dt) {
  clock_s_ += dt;
  if (!move_) {
    vx_ = vy_ = vz_ = 0;
    return;
  }
  Move& m = *move_;
  if (clock_s_ - m.started_s > m.request.timeout_s) {
    vx_ = vy_ = vz_ = 0;
    finish(MoveStatus::timed_out, "not settled within " + std::to_string(m.request.timeout_s) + " s");
    return;
  }
  const StagePosition& t = m.request.target;
  const double ex = t.x_um - pos_.x_um, ey = t.y_um - pos_.y_um, ez = t.z_um - pos_.z_um;
  const double d = std::sqrt(ex * ex + ey * ey + ez * ez);
  if (d > dyn_.fine_range_um) {
    // Coarse: accelerate to the commanded speed, brake to reach the fine range.
    const double speed = std::sqrt(vx_ * vx_ + vy_ * vy_ + vz_ * vz_);
    const double brake = std::sqrt(2 * dyn_.accel_um_s2 * (d - dyn_.fine_range_um));
    const double want = std::min(m.request.speed_um_s, brake);
    const double s = want > speed ? std::min(want, speed + dyn_.accel_um_s2 * dt) : want;
    vx_ = s * ex / d, vy_ = s * ey / d, vz_ = s * ez / d;
    const double stepd = std::min(s * dt, d - dyn_.fine_range_um * 0.5);
    pos_.x_um += stepd * ex / d, pos_.y_um += stepd * ey / d, pos_.z_um += stepd * ez / d;
    m.settled_for_s = 0;
    return;
  }
  // Fine: the piezo settles exponentially, never faster than the speed limit.
  const double k = 1 - std::exp(-dt / dyn_.fine_time_constant_s);
  double mx = ex * k, my = ey * k, mz = ez * k;
  const double md = std::sqrt(mx * mx + my * my + mz * mz), cap = m.request.speed_um_s * dt;
  if (md > cap) mx *= cap / md, my *= cap / md, mz *= cap / md;
  pos_.x_um += mx, pos_.y_um += my, pos_.z_um += mz;
  vx_ = mx / dt, vy_ = my / dt, vz_ = mz / dt;
  if (d < dyn_.fine_resolution_um) {
    // Within one fine step: the piezo holds the nearest step to the target.
    auto q = [&](double v) { return std::round(v / dyn_.fine_resolution_um) * dyn_.fine_resolution_um; };
    pos_ = {q(t.x_um), q(t.y_um), q(t.z_um)};
    vx_ = vy_ = vz_ = 0;
    m.settled_for_s += dt;
    if (m.settled_for_s >= dyn_.settle_time_s) finish(MoveStatus::done, "");
  } else {
    m.settled_for_s = 0;
  }
}

}  // namespace multiscope::stage
