#include "emulated_axis.h"

#include <algorithm>
#include <cmath>

namespace multiscope::emulator {

void EmulatedAxis::start(double now, double target, double settle_s, bool busy_forever) {
  update(now);
  target_ = std::clamp(target, min_, max_);
  move_settle_s_ = settle_s;
  busy_forever_ = busy_forever;
  moving_ = pos_ != target_;
  if (!moving_) arrived_t_ = now;
}

void EmulatedAxis::update(double now) {
  const double dt = std::max(0.0, now - t_);
  t_ = now;
  if (moving_) {
    const double step = speed_ * dt, left = target_ - pos_;
    if (std::abs(left) <= step) {
      // Arrived part-way through dt: the settling started then.
      arrived_t_ = now - (step - std::abs(left)) / std::max(speed_, 1e-12);
      pos_ = target_;
      moving_ = false;
    } else {
      pos_ += std::copysign(step, left);
    }
  }
  const double out = pos_ < min_ ? min_ - pos_ : pos_ > max_ ? pos_ - max_ : 0;
  worst_ = std::max(worst_, out);
}

void EmulatedAxis::stop(double now) {
  update(now);
  target_ = pos_;
  moving_ = false;
  busy_forever_ = false;
  move_settle_s_ = 0;
  arrived_t_ = now;
}

bool EmulatedAxis::on_target(double now) const {
  return !moving_ && !busy_forever_ && now - arrived_t_ >= std::max(settle_s_, move_settle_s_);
}

double EmulatedAxis::time_to_target() const { return std::abs(target_ - pos_) / std::max(speed_, 1e-12); }

}  // namespace multiscope::emulator
