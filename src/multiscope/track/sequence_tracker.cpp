#include "multiscope/track/sequence_tracker.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/match/ncc_search.h"

namespace multiscope::track {

SequenceTracker::SequenceTracker(match::NccModel model, SequenceTrackerOptions options,
                                 std::optional<SequencePose> start)
    : model_(std::move(model)), opt_(options) {
  match::validate(opt_.angles, "tracker angles");
  if (!(opt_.min_score >= 0 && opt_.min_score <= 100)) throw InputError("tracker: min score must be within 0..100");
  if (!(opt_.window_px > 0) || !(opt_.angle_window_deg >= 0))
    throw InputError("tracker: the search window must be positive and the angle window not negative");
  if (!model_.options().angles.covers(opt_.angles))
    throw InputError("tracker: the model was made for angles " + std::to_string(model_.options().angles.min_deg) + ":" +
                     std::to_string(model_.options().angles.max_deg) + ", narrower than the tracker's " +
                     std::to_string(opt_.angles.min_deg) + ":" + std::to_string(opt_.angles.max_deg));
  if (start) {
    if (!std::isfinite(start->x_px) || !std::isfinite(start->y_px) || !std::isfinite(start->angle_deg))
      throw InputError("tracker: the start pose must be finite");
    x_.reset(start->x_px), y_.reset(start->y_px), a_.reset(start->angle_deg);
    tracking_ = true;
  }
}

match::AngleRange SequenceTracker::angle_window(double a) const {
  const double w = opt_.angle_window_deg;
  if (opt_.angles.full_circle()) {
    const double c = match::wrap_deg(a);
    return {c - w, c + w};
  }
  // A bounded rotation: the window inside the range (the prediction may overshoot its end).
  const double c = std::clamp(a, opt_.angles.min_deg, opt_.angles.max_deg);
  return {std::max(opt_.angles.min_deg, c - w), std::min(opt_.angles.max_deg, c + w)};
}

std::optional<match::Match> SequenceTracker::search_window(const cv::Mat& frame, double dt) {
  const double px = x_.predict(dt), py = y_.predict(dt);
  const double r = opt_.window_px + 0.5 * std::hypot(x_.v, y_.v) * dt;
  if (!std::isfinite(px) || !std::isfinite(py) || !std::isfinite(r)) return std::nullopt;
  const cv::Rect want(int(std::floor(px - r)), int(std::floor(py - r)), int(2 * r) + 2, int(2 * r) + 2);
  const cv::Rect region = want & cv::Rect(0, 0, frame.cols, frame.rows);
  if (region.area() == 0) return std::nullopt;
  match::SearchOptions so;
  so.region = region;
  so.angles = angle_window(a_.predict(dt));
  so.min_score = opt_.min_score;
  const auto found = match::find_matches(model_, frame, so);
  if (found.empty()) return std::nullopt;
  return found[0];
}

std::optional<match::Match> SequenceTracker::search_all(const cv::Mat& frame) const {
  match::SearchOptions so;
  so.angles = opt_.angles;
  so.min_score = opt_.min_score;
  const auto found = match::find_matches(model_, frame, so);
  if (found.empty()) return std::nullopt;
  return found[0];
}

SequenceStep SequenceTracker::update(const cv::Mat& frame, double t_s) {
  if (frame.empty() || frame.type() != CV_8UC1) throw InputError("tracker: frames must be 8-bit grey");
  double dt = started_ ? t_s - last_t_ : 0.0;
  if (!std::isfinite(dt) || dt < 0) dt = 0;  // a source without times: follow the last frame's pose
  std::optional<match::Match> m;
  if (tracking_) m = search_window(frame, dt);
  const bool whole_frame = !m;
  if (!m) m = search_all(frame);
  SequenceStep s;
  if (m) {
    // The angle unwrapped next to the last one, so that turns add up.
    const double apred = a_.initialised ? a_.predict(dt) : m->angle_deg;
    const double angle = apred + match::wrap_deg(m->angle_deg - apred);
    if (whole_frame || !tracking_) {
      x_.reset(m->x), y_.reset(m->y), a_.reset(angle);
    } else {
      x_.update(m->x, dt), y_.update(m->y, dt), a_.update(angle, dt);
    }
    tracking_ = true;
    lost_ = 0;
    s.found = true;
    s.reacquired = whole_frame && started_;
    s.x_px = m->x, s.y_px = m->y;
    s.angle_deg = match::wrap_deg(m->angle_deg);
    s.score = m->score;
  } else {
    if (tracking_) x_.coast(dt), y_.coast(dt), a_.coast(dt);
    ++lost_;
    s.x_px = x_.x, s.y_px = y_.x;
    s.angle_deg = match::wrap_deg(a_.x);
  }
  s.lost_frames = lost_;
  started_ = true;
  last_t_ = t_s;
  return s;
}

}  // namespace multiscope::track
