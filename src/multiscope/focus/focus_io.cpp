#include "multiscope/focus/focus_io.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::focus {

void check(const FocusIO& io) {
  const bool cameras = io.cameras || (io.capture && !io.names.empty());
  if (!cameras || !io.stage || !io.wait) throw InputError("focus: cameras, stage and wait are all required");
}

camera::CameraCapture capture(FocusIO& io) { return io.cameras ? io.cameras->capture() : io.capture(); }

int camera_count(const FocusIO& io) { return io.cameras ? int(io.cameras->count()) : int(io.names.size()); }

std::string camera_name(const FocusIO& io, int camera) {
  if (io.cameras) return io.cameras->name(camera);
  return camera >= 0 && camera < int(io.names.size()) ? io.names[size_t(camera)] : std::to_string(camera);
}

double clamp_to_travel(const stage::Stage& stage, double z_um) {
  const stage::StageTravel& t = stage.limits();
  return std::clamp(z_um, t.z_min_um, t.z_max_um);
}

double move_z_and_settle(FocusIO& io, double z_um, const ZMoveOptions& o) {
  const stage::StagePosition at = io.stage->position();
  stage::MoveRequest r;
  r.target = {at.x_um, at.y_um, z_um};
  r.speed_um_s = std::min(o.speed_um_s, io.stage->limits().max_speed_um_s);
  r.timeout_s = o.timeout_s;
  std::future<stage::MoveResult> done = io.stage->move_to(r);
  double waited = 0;
  while (done.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
    if (waited > o.timeout_s + 1.0) {
      io.stage->stop("focus: the z move did not end");
      throw RuntimeFailure("focus: the stage's z move to " + std::to_string(z_um) + " um did not end within " +
                           std::to_string(o.timeout_s) + " s");
    }
    io.wait(o.poll_s);
    waited += o.poll_s;
  }
  const stage::MoveResult m = done.get();
  if (m.status != stage::MoveStatus::done)
    throw RuntimeFailure("focus: the stage's z move to " + std::to_string(z_um) + " um " + stage::to_string(m.status) +
                         (m.reason.empty() ? "" : ": " + m.reason));
  io.wait(o.frame_interval_s);
  return waited + o.frame_interval_s;
}

std::vector<double> score_views(const camera::CameraCapture& capture, const std::vector<std::optional<Region>>& regions,
                                Measure measure) {
  std::vector<double> s(capture.raw.size(), NAN);
  for (size_t v = 0; v < capture.raw.size() && v < regions.size(); ++v)
    if (regions[v]) s[v] = sharpness(capture.raw[v].image, measure, *regions[v]);
  return s;
}

double capture_z_um(const camera::CameraCapture& capture, const stage::Stage& stage) {
  for (const camera::Frame& f : capture.raw)
    if (f.stage_um) return f.stage_um->z;
  return stage.position().z_um;
}

}  // namespace multiscope::focus
