#include "table3.h"

#include <cmath>
#include <limits>

#include "multiscope/common/error.h"
#include "multiscope/control/selective_fov.h"
#include "multiscope/stage/simulated_stage.h"
#include "paper_figures.h"

namespace multiscope::experiments {

namespace {
// Least-squares line px = a * stage + b over (stage um, px along): the moving
// distance is a * stroke.
void fit_line(const std::vector<cv::Point2d>& xy, double stroke_um, Table3View& tv) {
  const double n = double(xy.size());
  if (n < 2) return;
  double sx = 0, sy = 0, sxx = 0, sxy = 0, lo = 1e300, hi = -1e300;
  for (const auto& p : xy)
    sx += p.x, sy += p.y, sxx += p.x * p.x, sxy += p.x * p.y, lo = std::min(lo, p.y), hi = std::max(hi, p.y);
  const double a = (n * sxy - sx * sy) / (n * sxx - sx * sx), b = (sy - a * sx) / n;
  double e2 = 0;
  for (const auto& p : xy) e2 += (p.y - a * p.x - b) * (p.y - a * p.x - b);
  tv.moving_distance_px = std::abs(a) * stroke_um;
  tv.peak_to_peak_px = hi - lo;
  tv.fit_rms_px = std::sqrt(e2 / n);
}

// Each view's row of the table, and the ratios to the low zoom.
void finish_views(Table3Result& r, const ExperimentRig& rig, const Table3Options& o, int total,
                  const std::vector<std::vector<cv::Point2d>>& fit_xy, const std::vector<int>& lost) {
  for (size_t v = 0; v < rig.views.size(); ++v) {
    Table3View tv;
    tv.name = rig.views[v].name;
    tv.zoom = rig.views[v].zoom;
    tv.frames = total;
    tv.lost_frames = lost[v];
    fit_line(fit_xy[v], o.stroke_um, tv);
    tv.true_moving_distance_px = cv::norm(rig.true_views[v].to_px({o.stroke_um, 0}) - rig.true_views[v].to_px({0, 0}));
    tv.expected_ratio = rig.expected_ratio(v);
    if (v < paper::kTable3MovingPx.size()) tv.paper_moving_distance_px = paper::kTable3MovingPx[v];
    r.views.push_back(tv);
  }
  for (auto& tv : r.views) {
    if (r.views[0].moving_distance_px > 0 && tv.moving_distance_px > 0) {
      tv.ratio = tv.moving_distance_px / r.views[0].moving_distance_px;
      tv.ratio_error_pct = (tv.ratio / tv.expected_ratio - 1) * 100;
    } else {
      tv.ratio_error_pct = NAN;
    }
  }
}
}  // namespace

Table3Result run_table3(const ExperimentRig& rig, const Table3Options& o) {
  if (!(o.stroke_um > 0) || o.cycles < 1 || !(o.period_s > 0) || !(o.frame_rate_hz > 0))
    throw InputError("table3: stroke, cycles, period and frame rate must be positive");
  const sim::PartSpec spec = ic_part(7, {0, 0}, 0).spec;
  const track::TargetModel model = teach_part(rig, spec);
  const std::vector<sim::PlacedPart> parts = {ic_part(7, {o.part_a.x, o.part_a.y}, o.part_a.z),
                                              ic_part(7, {o.part_b.x, o.part_b.y}, o.part_b.z)};
  const sim::MicroscopeSimulator scene = simulator_with(rig, parts);
  const size_t nv = rig.views.size();

  stage::SimulatedStage st(rig.rig.stage);
  camera::CameraSet cams = sim_cameras(rig, scene, [&st] { return st.position(); });
  control::SineTrajectory sine;
  sine.amplitude_um = o.stroke_um / 2;
  sine.period_s = o.period_s;
  const double dt = 1.0 / o.frame_rate_hz;
  const int total = int(std::lround(o.cycles * o.period_s * o.frame_rate_hz));

  track::MultiViewTracker tracker(rig.views);
  tracker.add_target(model, cv::Point2d(o.part_a.x, o.part_a.y), o.part_a.z);
  tracker.add_target(model, cv::Point2d(o.part_b.x, o.part_b.y), o.part_b.z);

  // Per view, the motion direction in its pixels (the image of stage +x).
  std::vector<cv::Point2d> dir(nv);
  for (size_t v = 0; v < nv; ++v) {
    const cv::Point2d d = rig.views[v].to_px({1, 0}) - rig.views[v].to_px({0, 0});
    dir[v] = d / cv::norm(d);
  }
  Table3Result r;
  r.rig = rig.rig.name;
  r.calibrated = rig.calibrated;
  std::vector<std::vector<cv::Point2d>> fit_xy(nv);  // (stage um, px along)
  std::vector<int> lost(nv, 0), seen(nv, 0);
  for (int i = 0; i < total; ++i) {
    const double t = i * dt;
    const double stage_x = st.position().x_um;
    const track::TrackFrame f = tracker.update(capture_views(cams), t);
    const sim::FrameTruth truth = scene.truth({stage_x, 0}, uint64_t(i + 1));
    Table3Sample s;
    s.t_s = t;
    s.stage_command_um = sine.at(t).x;
    s.stage_um = stage_x;
    s.along_px.assign(nv, std::numeric_limits<double>::quiet_NaN());
    for (size_t k = 0; k < f.targets.size(); ++k) {
      const track::TargetState& ts = f.targets[k];
      r.max_error_um = std::max(r.max_error_um, ts.tracked ? cv::norm(ts.um - truth.objects[k].world_um) : 1e9);
      for (size_t v = 0; v < nv; ++v) {
        if (truth.objects[k].views[v].visibility != sim::Visibility::full) continue;
        ++seen[v];
        const track::ViewObservation& ob = ts.views[v];
        if (!ob.found) {
          ++lost[v];
          continue;
        }
        if (k == 0) {
          const double along = ob.px.dot(dir[v]);
          s.along_px[v] = along;
          fit_xy[v].emplace_back(stage_x, along);
        }
      }
    }
    if (o.keep_samples) r.samples.push_back(s);
    // Command the next sine point, at the speed that gets there in one frame.
    const double next = sine.at(t + dt).x;
    stage::MoveRequest mr;
    mr.target = {next, 0, 0};
    mr.speed_um_s = std::min(rig.rig.stage.max_speed_um_s, std::abs(next - stage_x) / dt * 1.05 + 1);
    st.move_to(mr);
    st.advance(dt);
    if (o.progress && (i % 30 == 0 || i + 1 == total)) o.progress(i + 1, total);
  }
  r.frames = total;
  finish_views(r, rig, o, total, fit_xy, lost);
  return r;
}

}  // namespace multiscope::experiments
