#include "recognition.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "multiscope/common/error.h"
#include "multiscope/match/angle_range.h"
#include "multiscope/match/ncc_search.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/sim/sim_camera.h"

namespace multiscope::experiments {

namespace {
struct Pose {
  cv::Point2d um;
  double angle;
  bool random;
};

// The seeded random poses, then the sweep at the origin.
std::vector<Pose> trial_poses(uint64_t seed, const RecognitionOptions& o) {
  std::vector<Pose> poses;
  std::mt19937_64 rng(seed * 7919 + 17);
  std::uniform_real_distribution<double> ang(0, 360), off(-o.max_offset_um, o.max_offset_um);
  for (int i = 0; i < o.random_angles; ++i) {
    const double a = ang(rng), x = off(rng), y = off(rng);
    poses.push_back({{x, y}, a, true});
  }
  if (o.sweep_step_deg > 0)
    for (int a = 0; a < 360; a += o.sweep_step_deg) poses.push_back({{0, 0}, double(a), false});
  return poses;
}

// One view's full-frame search against the truth, into the trial and the
// view's totals; returns the search time in ms.
double try_view(const ExperimentRig& rig, const track::TargetModel& model, size_t v, const cv::Mat& img,
                const sim::ObjectTruth& truth, const RecognitionOptions& o, const Pose& p, RecognitionTrial& tr,
                RecognitionView& rv, double& worst_err) {
  match::SearchOptions so;
  so.angles = {-180, 180};
  so.min_score = o.min_score;
  const auto t0 = std::chrono::steady_clock::now();
  const auto found = match::find_matches(*model.per_view[v], img, so);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  double err_for_worst = 1e9;  // a miss is the worst
  if (!found.empty()) {
    const match::Match& m = found[0];
    const cv::Point2d c = track::object_center_px(model, int(v), {m.x, m.y}, m.angle_deg);
    const double view_angle = rig.views[v].angle_to_view_deg(model.angle0_deg + m.angle_deg);
    const double pe = cv::norm(c - truth.views[v].center_px);
    const double ae = std::abs(match::wrap_deg(view_angle - truth.views[v].angle_deg));
    tr.score[v] = m.score;
    tr.position_error_px[v] = pe;
    tr.angle_error_deg[v] = ae;
    tr.recognised[v] = pe <= o.position_tol_px && ae <= o.angle_tol_deg;
    err_for_worst = tr.recognised[v] ? ae : 1e6 + ae;
    if (tr.recognised[v]) {
      ++rv.recognised;
      rv.max_position_error_px = std::max(rv.max_position_error_px, pe);
      rv.max_angle_error_deg = std::max(rv.max_angle_error_deg, ae);
      rv.min_score = std::min(rv.min_score, m.score);
    }
  }
  if (err_for_worst > worst_err) worst_err = err_for_worst, rv.worst_angle_deg = p.angle;
  return ms;
}
}  // namespace

RecognitionResult run_recognition(const ExperimentRig& rig, const RecognitionOptions& o) {
  if (o.random_angles < 0 || o.sweep_step_deg < 0 || (o.random_angles == 0 && o.sweep_step_deg == 0))
    throw InputError("recognition: no angles to try (random angles and sweep step both 0)");
  const sim::PartSpec spec = ic_part(7, {0, 0}, 0).spec;
  const track::TargetModel model = teach_part(rig, spec);
  const size_t nv = rig.views.size();

  const std::vector<Pose> poses = trial_poses(rig.seed, o);

  const sim::MicroscopeSimulator base = simulator_with(rig, {});
  // One pose per capture (frame indices 1, 2, ...), through the rig's cameras
  // and their pipelines; the stage stays at the origin.
  sim::MicroscopeSimulator scene = base;
  camera::CameraSet cams = rig::open_rig_cameras(
      rig.rig, sim::camera_sources([&scene] { return scene; }, [] { return stage::StagePosition{}; }, 1));

  RecognitionResult r;
  r.rig = rig.rig.name;
  r.angles = int(poses.size());
  r.views.resize(nv);
  std::vector<double> worst_err(nv, -1), search_ms(nv, 0);
  for (size_t v = 0; v < nv; ++v) r.views[v].name = rig.views[v].name, r.views[v].zoom = rig.views[v].zoom;
  for (size_t i = 0; i < poses.size(); ++i) {
    const Pose& p = poses[i];
    scene = base.with_objects({ic_part(7, p.um, p.angle)}, std::nullopt);
    const std::vector<cv::Mat> frames = capture_views(cams);
    const sim::FrameTruth truth = scene.truth({0, 0}, uint64_t(i + 1));
    RecognitionTrial tr;
    tr.angle_deg = p.angle;
    tr.random = p.random;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    tr.recognised.assign(nv, false);
    tr.score.assign(nv, 0);
    tr.position_error_px.assign(nv, nan);
    tr.angle_error_deg.assign(nv, nan);
    for (size_t v = 0; v < nv; ++v) {
      RecognitionView& rv = r.views[v];
      if (!model.per_view[v] || truth.objects[0].views[v].visibility != sim::Visibility::full) continue;
      ++rv.trials;
      search_ms[v] += try_view(rig, model, v, frames[v], truth.objects[0], o, p, tr, rv, worst_err[v]);
    }
    r.trials.push_back(std::move(tr));
    if (o.progress && (i % 20 == 0 || i + 1 == poses.size())) o.progress(int(i + 1), int(poses.size()));
  }
  for (size_t v = 0; v < nv; ++v) {
    RecognitionView& rv = r.views[v];
    rv.rate_pct = rv.trials ? 100.0 * rv.recognised / rv.trials : 0;
    rv.mean_search_ms = rv.trials ? search_ms[v] / rv.trials : 0;
  }
  return r;
}

}  // namespace multiscope::experiments
