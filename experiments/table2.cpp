#include "table2.h"

#include <cmath>

#include "multiscope/common/error.h"
#include "paper_figures.h"

namespace multiscope::experiments {

Table2Result run_table2(const ExperimentRig& rig, const Table2Options& o) {
  if (o.frames < 1) throw InputError("table2: frames must be at least 1");
  if (!std::isfinite(o.stage_z_um)) throw InputError("table2: the stage's z must be finite");
  const sim::PartSpec spec = ic_part(7, {0, 0}, 0).spec;  // two identical ICs
  const track::TargetModel model = teach_part(rig, spec, 4, o.stage_z_um);
  const std::vector<sim::PlacedPart> parts = {ic_part(7, {o.part_a.x, o.part_a.y}, o.part_a.z),
                                              ic_part(7, {o.part_b.x, o.part_b.y}, o.part_b.z)};
  const sim::MicroscopeSimulator scene = simulator_with(rig, parts);
  const stage::StagePosition at{0, 0, o.stage_z_um};
  camera::CameraSet cams = sim_cameras(rig, scene, [at] { return at; });
  const size_t nv = rig.views.size();
  const sim::FrameTruth truth = scene.truth({0, 0}, 0);
  for (size_t v = 0; v < nv; ++v)
    for (const auto& obj : truth.objects)
      if (obj.views[v].visibility != sim::Visibility::full)
        throw InputError("table2: part " + std::to_string(obj.index + 1) + " is not wholly inside view " +
                         rig.views[v].name + "; place both parts inside the high-zoom field");

  track::MultiViewTracker tracker(rig.views);
  tracker.add_target(model);
  tracker.add_target(model);
  std::vector<std::vector<double>> d(nv);
  double fused_sum = 0;
  int fused_n = 0;
  for (int i = 0; i < o.frames; ++i) {
    const track::TrackFrame f = tracker.update(capture_views(cams), i / 30.0);
    if (f.distances.empty()) continue;
    const track::TargetDistance& td = f.distances[0];
    if (f.targets[0].tracked && f.targets[1].tracked) fused_sum += td.um, ++fused_n;
    for (size_t v = 0; v < nv; ++v)
      if (td.px[v] >= 0) d[v].push_back(td.px[v]);
  }
  Table2Result r;
  r.rig = rig.rig.name;
  r.calibrated = rig.calibrated;
  r.true_distance_um = cv::norm(truth.objects[0].world_um - truth.objects[1].world_um);
  r.measured_distance_um = fused_n ? fused_sum / fused_n : 0;
  for (size_t v = 0; v < nv; ++v) {
    Table2View tv;
    tv.name = rig.views[v].name;
    tv.zoom = rig.views[v].zoom;
    tv.frames = int(d[v].size());
    double s = 0, s2 = 0;
    for (double x : d[v]) s += x, s2 += x * x;
    if (tv.frames > 0) {
      tv.distance_px = s / tv.frames;
      tv.distance_std_px = std::sqrt(std::max(0.0, s2 / tv.frames - tv.distance_px * tv.distance_px));
    }
    tv.true_distance_px = cv::norm(truth.objects[0].views[v].center_px - truth.objects[1].views[v].center_px);
    tv.expected_ratio = rig.expected_ratio(v);
    tv.true_ratio = rig.true_ratio(v);
    if (v < paper::kTable2DistancePx.size()) {
      tv.paper_distance_px = paper::kTable2DistancePx[v];
      tv.paper_ratio = paper::kTable2Ratio[v];
    }
    r.views.push_back(tv);
  }
  for (auto& tv : r.views) {
    if (r.views[0].distance_px > 0 && tv.frames > 0) {
      tv.ratio = tv.distance_px / r.views[0].distance_px;
      tv.ratio_error_pct = (tv.ratio / tv.expected_ratio - 1) * 100;
    } else {
      tv.ratio_error_pct = NAN;  // not measured: shown as such, never as 0
    }
  }
  return r;
}

}  // namespace multiscope::experiments
