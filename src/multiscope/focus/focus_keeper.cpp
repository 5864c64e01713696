#include "multiscope/focus/focus_keeper.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/focus/target_region.h"

namespace multiscope::focus {

namespace {
// Frames without the target before keep_in_focus gives up.
constexpr int kLostAfterFrames = 10;
}  // namespace

FocusKeeper::FocusKeeper(double focus_z_um, const KeepFocusOptions& o) : o_(o), focus_z_um_(focus_z_um) {
  if (!(o.dither_um > 0) || !(o.width_um > 0) || !(o.gain > 0) || !(o.rate_gain >= 0) || !(o.max_step_um > 0) ||
      !(o.frame_interval_s > 0))
    throw InputError("keep focus: dither, width, gains, step and frame interval must be positive");
  if (o.dither_period_frames < 3 || o.window_frames < 3)
    throw InputError("keep focus: the dither's period and the fit's window need at least 3 frames");
  if (!std::isfinite(focus_z_um)) throw InputError("keep focus: the starting z must be finite");
}

// The fit over the window, its centre brought to t_now; nothing when the
// frames' z do not spread enough to tell.
std::optional<double> FocusKeeper::fit_centre(double t_now) const {
  if (int(window_.size()) < o_.window_frames / 2 + 1) return std::nullopt;
  const double w2 = o_.width_um * o_.width_um;
  // u: each frame's z less the drift between it and now.
  double n = 0, su = 0, sy = 0, suu = 0, suy = 0;
  for (const Sample& q : window_) {
    const double u = q.z_um - rate_um_s_ * (q.t_s - t_now), y = q.log_s + u * u / (2 * w2);
    n += 1, su += u, sy += y, suu += u * u, suy += u * y;
  }
  const double var_u = suu / n - (su / n) * (su / n);
  if (!(var_u >= 0.1 * o_.dither_um * o_.dither_um)) return std::nullopt;
  const double slope = (suy / n - (su / n) * (sy / n)) / var_u;
  return slope * w2;
}

double FocusKeeper::update(double t_s, double z_um, double sharpness) {
  if (sharpness > 0 && std::isfinite(z_um) && std::isfinite(t_s)) {
    window_.push_back({t_s, z_um, std::log(sharpness)});
    if (int(window_.size()) > o_.window_frames) window_.erase(window_.begin());
    // Alpha-beta: predict to now, correct by the fit.
    const double dt = last_t_ ? std::max(t_s - *last_t_, 0.0) : 0.0;
    focus_z_um_ += rate_um_s_ * dt;
    last_t_ = t_s;
    if (const std::optional<double> c = fit_centre(t_s)) {
      const double r = *c - focus_z_um_;
      focus_z_um_ += std::clamp(o_.gain * r, -o_.max_step_um, o_.max_step_um);
      if (dt > 0) rate_um_s_ += o_.rate_gain * r / (o_.window_frames * o_.frame_interval_s);
    }
  }
  ++frame_;
  const double phase = 2 * CV_PI * double(frame_ % o_.dither_period_frames) / o_.dither_period_frames;
  return focus_z_um_ + rate_um_s_ * o_.frame_interval_s + o_.dither_um * std::sin(phase);
}

KeepFocusResult keep_in_focus(FocusIO& io, track::MultiViewTracker& tracker, int target, int frames,
                              const KeepFocusOptions& o, const std::function<void(const KeptFrame&)>& on_frame) {
  check(io);
  const int view = o.view < 0 ? camera_count(io) - 1 : o.view;
  if (view < 0 || view >= camera_count(io)) throw InputError("keep focus: no such view");
  if (frames < 1) throw InputError("keep focus: at least one frame");
  FocusKeeper keeper(io.stage->position().z_um, o);
  KeepFocusResult res;
  double t = 0;
  int unseen = 0;
  for (int i = 0; i < frames; ++i) {
    const camera::CameraCapture c = capture(io);
    KeptFrame k;
    k.t_s = t;
    k.z_um = capture_z_um(c, *io.stage);
    const track::TrackFrame f = tracker.update(c.filtered, t);
    const track::TargetState& st = f.targets.at(size_t(target));
    k.tracked = st.tracked;
    if (st.tracked) {
      unseen = 0;
      const auto regions = target_regions(tracker.views(), st.um, st.angle_deg, st.size_um, o.keep);
      if (regions[size_t(view)]) {
        k.sharpness = sharpness(c.raw[size_t(view)].image, o.measure, *regions[size_t(view)]);
        const stage::StagePosition at = io.stage->position();
        stage::MoveRequest r;
        r.target = {at.x_um, at.y_um, clamp_to_travel(*io.stage, keeper.update(t, k.z_um, k.sharpness))};
        r.speed_um_s = io.stage->limits().max_speed_um_s;
        io.stage->move_to(r);  // supersedes the running move
      }
    } else if (++unseen > kLostAfterFrames) {
      res.reason = "target " + st.name + " lost for " + std::to_string(unseen) + " frames";
      break;
    }
    k.focus_z_um = keeper.focus_z_um();
    ++res.frames;
    res.list.push_back(k);
    if (on_frame) on_frame(k);
    io.wait(o.frame_interval_s);
    t += o.frame_interval_s;
  }
  return res;
}

}  // namespace multiscope::focus
