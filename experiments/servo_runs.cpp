#include "servo_runs.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "multiscope/common/error.h"
#include "multiscope/stage/simulated_stage.h"

namespace multiscope::experiments {

ServoRun servo_once(const ExperimentRig& rig, const track::TargetModel& model, const sim::Scene& scene, size_t part,
                    const control::ServoOptions& options) {
  const sim::MicroscopeSimulator world = simulator_with(rig, scene.parts, scene.gripper);
  stage::SimulatedStage st(rig.rig.stage);
  camera::CameraSet cams = sim_cameras(rig, world, [&st] { return st.position(); });
  uint64_t frame = 0;
  control::ServoIO io;
  io.stage = &st;
  io.capture = [&] {
    camera::CameraCapture c = cams.capture();
    frame = c.raw[0].sequence;
    return c.filtered;
  };
  io.wait = [&](double dt) { st.advance(dt); };
  track::MultiViewTracker tracker(rig.views);
  const int id = tracker.add_target(model);
  const int high = rig.rig.reference_camera();
  const control::ServoResult res = control::center_target(tracker, id, high, io, options);
  ServoRun run;
  run.start_um = {scene.parts.at(part).x_um, scene.parts.at(part).y_um};
  run.angle_deg = scene.parts.at(part).angle_deg;
  run.succeeded = res.succeeded;
  run.reason = res.reason;
  run.time_s = res.time_s;
  run.frames = res.frames;
  run.residual_px = res.residual_px;
  run.residual_um = res.residual_um;
  run.path_um = res.path_um;
  // Truth: where the part really is in the high zoom, against its centre.
  const stage::StagePosition s = st.position();
  const sim::FrameTruth truth = world.truth({s.x_um, s.y_um}, frame);
  const geometry::ViewGeometry& g = rig.true_views[size_t(high)];
  const cv::Point2d centre((g.size_px.width - 1) / 2.0, (g.size_px.height - 1) / 2.0);
  const cv::Point2d at = truth.objects.at(part).views[size_t(high)].center_px;
  run.true_residual_px = cv::norm(at - centre);
  run.true_residual_um = cv::norm(g.to_um(at) - g.to_um(centre));
  return run;
}

ServoRunsResult run_servo(const ExperimentRig& rig, const ServoRunsOptions& o) {
  if (o.runs < 1) throw InputError("servo: runs must be at least 1");
  const sim::PartSpec spec = ic_part(7, {0, 0}, 0).spec;
  const track::TargetModel model = teach_part(rig, spec);
  // Starts: inside the low-zoom field with the whole part in it, and where
  // the stage can bring the part to the high zoom's centre (travel).
  const geometry::ViewGeometry& low = rig.views[0];
  const cv::Size2d fov = low.fov_um();
  const double r_um = 0.5 * std::hypot(spec.length_um, spec.width_um + 2 * spec.lead_length_um) + 60;
  const cv::Point2d c = low.to_um({(low.size_px.width - 1) / 2.0, (low.size_px.height - 1) / 2.0});
  const stage::StageTravel& tr = rig.rig.stage;
  const double x0 = std::max(c.x - fov.width / 2 + r_um, -tr.x_max_um + 50),
               x1 = std::min(c.x + fov.width / 2 - r_um, -tr.x_min_um - 50);
  const double y0 = std::max(c.y - fov.height / 2 + r_um, -tr.y_max_um + 50),
               y1 = std::min(c.y + fov.height / 2 - r_um, -tr.y_min_um - 50);
  if (!(x1 > x0 && y1 > y0))
    throw InputError("servo: no start position is both in the low-zoom field and within travel");
  ServoRunsResult r;
  r.rig = rig.rig.name;
  r.start_region_um = {x0, y0, x1 - x0, y1 - y0};
  std::mt19937_64 rng(rig.seed * 104729 + 3);
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), ua(-180, 180);
  std::vector<double> times;
  for (int i = 0; i < o.runs; ++i) {
    const double x = ux(rng), y = uy(rng), a = ua(rng);
    const ServoRun run = servo_once(rig, model, scene_with(rig, {ic_part(7, {x, y}, a)}), 0, o.servo);
    ++r.runs;
    if (run.succeeded) {
      ++r.succeeded;
      times.push_back(run.time_s);
      r.max_time_s = std::max(r.max_time_s, run.time_s);
      r.max_residual_px = std::max(r.max_residual_px, run.residual_px);
      r.max_residual_um = std::max(r.max_residual_um, run.residual_um);
      r.max_true_residual_px = std::max(r.max_true_residual_px, run.true_residual_px);
      r.max_true_residual_um = std::max(r.max_true_residual_um, run.true_residual_um);
    }
    r.list.push_back(run);
    if (o.progress) o.progress(i + 1, o.runs);
  }
  if (!times.empty()) {
    std::sort(times.begin(), times.end());
    const size_t n = times.size();
    r.median_time_s = n % 2 ? times[n / 2] : 0.5 * (times[n / 2 - 1] + times[n / 2]);
  }
  return r;
}

}  // namespace multiscope::experiments
