#include "multiscope/track/gripper_path.h"

#include <algorithm>

#include "multiscope/common/error.h"

namespace multiscope::track {

namespace {
constexpr double kAcrossCheckDeg = 3;
constexpr double kAcrossWeight = 4;

constexpr double kPi = 3.14159265358979323846;

// b moved by whole turns to within half a turn of a (angles filtered unwrapped).
double near_angle(double a, double b) { return b + 360.0 * std::round((a - b) / 360.0); }

// The jaws' direction from both: their matched angles, and the direction across from one tip's corner to the
// other's. The corners, an opening apart and each placed to a fraction of a pixel, turn more precisely than a
// short jaw model does (whose matched angle is off by up to a degree beside a part's leads), so they weigh
// kAcrossWeight times a jaw. When neither jaw agrees with them within kAcrossCheckDeg a corner is wrong, and
// the median of the three is taken.
double both_jaws_angle(const TargetState& plus, const TargetState& minus) {
  const double b = near_angle(plus.angle_deg, minus.angle_deg);
  const cv::Point2d d = plus.um - minus.um;
  const double across = near_angle(plus.angle_deg, std::atan2(d.x, d.y) * 180 / kPi);
  if (std::abs(across - plus.angle_deg) <= kAcrossCheckDeg || std::abs(across - b) <= kAcrossCheckDeg)
    return (plus.angle_deg + b + kAcrossWeight * across) / (2 + kAcrossWeight);
  return plus.angle_deg + b + across - std::min({plus.angle_deg, b, across}) - std::max({plus.angle_deg, b, across});
}

}  // namespace

cv::Point2d jaw_normal(double angle_deg) {
  // The gripper's local +y in the world (sim/shapes.h's world_from_local: [c s; -s c]).
  const double a = angle_deg * kPi / 180;
  return {std::sin(a), std::cos(a)};
}

GripperPathEstimator::GripperPathEstimator(GripperPathOptions options) : opt_(options) {
  if (!(options.alpha > 0 && options.alpha <= 1 && options.beta >= 0 && options.beta < 2 && options.history > 0))
    throw InputError("gripper path: need 0 < alpha <= 1, 0 <= beta < 2 and a history of at least one estimate");
  for (AlphaBeta* f : {&x_, &y_, &z_, &angle_, &opening_}) f->alpha = options.alpha, f->beta = options.beta;
}

GripperEstimate GripperPathEstimator::update(double t_s, const TargetState& plus, const TargetState& minus,
                                             double z_um) {
  if (!std::isfinite(t_s) || (started_ && t_s < last_t_))
    throw InputError("gripper path: frame time " + std::to_string(t_s) + " s is before the last one");
  const int seen = int(plus.tracked) + int(minus.tracked);
  if (seen == 0) {  // neither jaw: carry the prediction forward
    const double dt = t_s - last_t_;
    if (started_)
      for (AlphaBeta* f : {&x_, &y_, &z_, &angle_, &opening_}) f->coast(dt);
    last_t_ = t_s;
  } else {
    const double last_angle = angle_.initialised ? angle_.x : 0.0;
    double angle;
    if (seen == 2) {
      angle = near_angle(last_angle, both_jaws_angle(plus, minus));
    } else {
      angle = near_angle(last_angle, plus.tracked ? plus.angle_deg : minus.angle_deg);
    }
    const cv::Point2d n = jaw_normal(angle);
    double opening = opening_.initialised ? opening_.predict(t_s - last_t_) : NAN;
    cv::Point2d tip;
    if (seen == 2) {
      opening = (plus.um - minus.um).dot(n);
      tip = (plus.um + minus.um) * 0.5;
    } else if (std::isfinite(opening)) {
      tip = plus.tracked ? plus.um - n * (opening / 2) : minus.um + n * (opening / 2);
    } else {  // one jaw and no opening yet: nothing to place the tip by
      return predict(t_s);
    }
    fold(t_s, tip, angle, opening, z_um);
  }
  GripperEstimate e = predict(t_s);
  e.tracked = seen > 0 && started_;
  e.jaws_seen = seen;
  path_.push_back(e);
  if (path_.size() > opt_.history) path_.erase(path_.begin(), path_.begin() + long(path_.size() - opt_.history));
  return e;
}

void GripperPathEstimator::fold(double t_s, cv::Point2d tip, double angle_deg, double opening_um, double z_um) {
  const double dt = started_ ? t_s - last_t_ : 0.0;
  x_.update(tip.x, dt);
  y_.update(tip.y, dt);
  angle_.update(angle_deg, dt);
  opening_.update(opening_um, dt);
  if (std::isfinite(z_um)) {
    z_.update(z_um, dt);
  } else if (z_.initialised) {
    z_.coast(dt);
  }
  started_ = true;
  last_t_ = t_s;
}

GripperEstimate GripperPathEstimator::predict(double t_s) const {
  GripperEstimate e;
  e.t_s = t_s;
  if (!started_) return e;
  const double dt = t_s - last_t_;
  e.tip_um = {x_.predict(dt), y_.predict(dt)};
  e.angle_deg = angle_.predict(dt);
  e.opening_um = opening_.predict(dt);
  e.z_um = z_.initialised ? z_.predict(dt) : NAN;
  e.velocity_um_s = {x_.v, y_.v, z_.initialised ? z_.v : 0.0};
  e.opening_rate_um_s = opening_.v;
  return e;
}

}  // namespace multiscope::track
