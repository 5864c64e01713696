#include "multiscope/control/selective_fov.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::control {

cv::Point2d SineTrajectory::at(double t_s) const {
  const double s = amplitude_um * std::sin(2 * CV_PI * t_s / period_s);
  return offset_um + axis * s;
}

ServoResult center_target(track::MultiViewTracker& tracker, int target, int high_view, ServoIO& io,
                          const ServoOptions& opt) {
  if (!io.capture || !io.wait || !io.stage) throw InputError("servo: capture, wait and stage are all required");
  const auto& views = tracker.views();
  if (high_view < 0 || high_view >= int(views.size())) throw InputError("servo: no such view");
  if (!(opt.tolerance_px > 0) || !(opt.frame_interval_s > 0) || !(opt.gain > 0) || opt.stable_frames < 1)
    throw InputError("servo: tolerance, frame interval, gain and stable frames must be positive");
  const double speed = std::min(opt.speed_um_s, io.stage->limits().max_speed_um_s);
  const geometry::ViewGeometry& high = views[size_t(high_view)];
  const cv::Point2d centre_px((high.size_px.width - 1) / 2.0, (high.size_px.height - 1) / 2.0);
  const cv::Point2d goal_um = high.to_um(centre_px);

  ServoResult res;
  double t = 0;
  int stable = 0, unseen = 0;
  while (t <= opt.timeout_s) {
    stage::StagePosition sp = io.stage->position();
    const std::vector<cv::Mat> frames = io.capture();
    if (io.frame_stage)
      if (const auto at = io.frame_stage()) sp = *at;
    res.path_um.emplace_back(sp.x_um, sp.y_um);
    const track::TrackFrame f = tracker.update(frames, t);
    ++res.frames;
    const track::TargetState& s = f.targets.at(size_t(target));
    if (!s.tracked) {
      if (++unseen > opt.acquire_frames) {
        io.stage->stop("servo: target lost");
        res.reason = "part " + s.name + " not found";
        res.time_s = t;
        return res;
      }
    } else {
      unseen = 0;
      // The residual as the high-zoom view measures it when it sees the part,
      // else from the fused estimate.
      const track::ViewObservation& hv = s.views[size_t(high_view)];
      const cv::Point2d at_px = hv.found ? hv.px : high.to_px(s.um);
      res.residual_px = cv::norm(at_px - centre_px);
      res.residual_um = cv::norm(high.to_um(at_px) - goal_um);
      const bool at_rest = !io.stage->moving();
      stable = (hv.found && res.residual_px <= opt.tolerance_px && at_rest) ? stable + 1 : 0;
      if (stable >= opt.stable_frames) {
        res.succeeded = true;
        res.time_s = t;
        return res;
      }
      // Move the stage by the error (world position of the part to the goal)
      // while the stage moves or the error is more than a quarter of the
      // tolerance; a new move supersedes the running one.
      const cv::Point2d err = (goal_um - (hv.found ? high.to_um(hv.px) : s.um)) * opt.gain;
      if (cv::norm(err) > 0.25 * opt.tolerance_px * high.um_per_px() || !at_rest) {
        stage::MoveRequest r;
        r.target = {sp.x_um + err.x, sp.y_um + err.y, sp.z_um};
        r.speed_um_s = speed;
        r.timeout_s = opt.timeout_s;
        const std::string why = stage::refusal_reason(io.stage->limits(), r);
        if (!why.empty()) {
          res.reason = "cannot centre the part: " + why;
          res.time_s = t;
          return res;
        }
        io.stage->move_to(r);  // supersedes a running move; completion is read from moving()
      }
    }
    io.wait(opt.frame_interval_s);
    t += opt.frame_interval_s;
  }
  io.stage->stop("servo: timeout");
  res.reason = "not centred within " + std::to_string(opt.timeout_s) + " s";
  res.time_s = t;
  return res;
}

}  // namespace multiscope::control
