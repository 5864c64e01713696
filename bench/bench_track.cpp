// Tracking benchmark: per frame triple (three 640x480 views), each camera's
// noise-exclusion pipeline and the tracker on three targets (two ICs and the
// gripper) while the stage moves: the vision's whole per-frame cost, one
// thread. Beside it, the peer a lab would write with OpenCV: per target and
// view, cv::matchTemplate (TM_CCOEFF_NORMED) over the same search window,
// once with the unrotated model (translation only) and once per degree of the
// tracker's angle window (templates rotated beforehand, not timed); neither
// has sub-pixel, masks or fusion. ratio = peer with angles / our tracking.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "bench_timing.h"
#include "experiments/world.h"
#include "multiscope/camera/memory_source.h"
#include "multiscope/rig/rig_cameras.h"

namespace ex = multiscope::experiments;
namespace ms = multiscope;

namespace {
using Clock = std::chrono::steady_clock;

struct TrackBench {
  ex::ExperimentRig rig;
  std::vector<ms::track::TargetModel> models;
  std::vector<std::vector<cv::Mat>> raw;  // per camera, the rendered frames (the cameras' output)
};

const TrackBench& bench_data() {
  static const TrackBench b = [] {
    TrackBench t;
    ex::RigSetup s;
    s.rig = "realistic";
    s.calibrate = ex::Calibrate::no;  // the nominal geometry is close enough to time the work
    t.rig = ex::make_rig(s);
    const ms::sim::PartSpec spec = ex::ic_part(7, {0, 0}, 0).spec;
    const ms::track::TargetModel ic = ex::teach_part(t.rig, spec);
    ms::sim::Gripper g;
    g.x_um = -1000, g.y_um = 1250;
    t.models = {ic, ic, ex::teach_gripper(t.rig, g)};
    t.models[1].name = "IC-2";
    const ms::sim::MicroscopeSimulator sim =
        ex::simulator_with(t.rig, {ex::ic_part(7, {-450, 300}, 35), ex::ic_part(7, {650, -350}, -20)}, g);
    t.raw.resize(size_t(sim.camera_count()));
    for (int i = 0; i < 60; ++i) {
      const cv::Point2d st(400 * std::sin(2 * CV_PI * i / 60.0), 0);
      const std::vector<cv::Mat> views = sim.render(st, uint64_t(i + 1));
      for (size_t v = 0; v < views.size(); ++v) t.raw[v].push_back(views[v]);
    }
    return t;
  }();
  return b;
}

// Per target and view, the model rotated to each degree of the tracker's
// angle window: the peer's templates, made once.
using PeerTemplates = std::vector<std::vector<std::vector<cv::Mat>>>;

PeerTemplates peer_templates(const TrackBench& b, double angle_window) {
  PeerTemplates rotated(b.models.size());
  for (size_t k = 0; k < b.models.size(); ++k) {
    rotated[k].resize(b.rig.views.size());
    for (size_t v = 0; v < b.rig.views.size(); ++v) {
      const auto& m = b.models[k].per_view[v];
      if (!m) continue;
      for (double a = -angle_window; a <= angle_window + 1e-9; a += 1) {
        const cv::Mat src = m->image();
        const cv::Mat r = cv::getRotationMatrix2D(cv::Point2f((src.cols - 1) / 2.f, (src.rows - 1) / 2.f), a, 1.0);
        cv::Mat out;
        cv::warpAffine(src, out, r, src.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
        rotated[k][v].push_back(out);
      }
    }
  }
  return rotated;
}

// The peer on the same filtered frames, over the window the tracker searched
// around each tracked target: the unrotated template only, or every angle.
double time_peer(const TrackBench& b, const PeerTemplates& rotated, const std::vector<cv::Mat>& f,
                 const ms::track::TrackFrame& tf, double window_px, bool with_angles) {
  const auto p0 = Clock::now();
  for (size_t k = 0; k < tf.targets.size(); ++k)
    for (size_t v = 0; v < f.size(); ++v) {
      const auto& m = b.models[k].per_view[v];
      if (!m || !tf.targets[k].tracked) continue;
      const cv::Point2d c = tf.targets[k].px[v];
      const int w = m->width() + 2 * int(window_px), h = m->height() + 2 * int(window_px);
      const cv::Rect roi = cv::Rect(int(c.x) - w / 2, int(c.y) - h / 2, w, h) & cv::Rect(0, 0, f[v].cols, f[v].rows);
      if (roi.width < m->width() || roi.height < m->height()) continue;
      const size_t mid = rotated[k][v].size() / 2;
      for (size_t r = with_angles ? 0 : mid; r < (with_angles ? rotated[k][v].size() : mid + 1); ++r) {
        cv::Mat res;
        cv::matchTemplate(f[v](roi), rotated[k][v][r], res, cv::TM_CCOEFF_NORMED);
        double mx;
        cv::Point loc;
        cv::minMaxLoc(res, nullptr, &mx, nullptr, &loc);
        benchmark::DoNotOptimize(loc);
      }
    }
  return ms::bench::ms_since(p0);
}

ms::track::MultiViewTracker three_target_tracker(const TrackBench& b) {
  ms::track::MultiViewTracker tracker(b.rig.views);
  tracker.add_target(b.models[0], cv::Point2d(-450, 300), 35);
  tracker.add_target(b.models[1], cv::Point2d(650, -350), -20);
  tracker.add_target(b.models[2], cv::Point2d(-1000, 1250), 0);
  return tracker;
}

void BM_Track_three_targets_three_views(benchmark::State& state) {
  cv::setNumThreads(1);  // one thread: OpenCV's own pool would add a second core
  const TrackBench& b = bench_data();
  // The rig's cameras replaying the rendered frames: what is timed is each
  // camera's pipeline, not the rendering.
  std::vector<std::unique_ptr<ms::camera::FrameSource>> sources;
  for (size_t v = 0; v < b.raw.size(); ++v)
    sources.push_back(std::make_unique<ms::camera::MemorySource>(b.raw[v], b.rig.rig.cameras[v].name, true));
  ms::camera::CameraSet cameras = ms::rig::rig_cameras(b.rig.rig, std::move(sources));
  ms::track::MultiViewTracker tracker = three_target_tracker(b);
  const double window_px = ms::track::TrackerOptions{}.window_px;
  const PeerTemplates rotated = peer_templates(b, ms::track::TrackerOptions{}.angle_window_deg);
  std::vector<double> ours, ours_track, peer, peer_angles;
  double t = 0;
  int tracked = 0, frames = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const std::vector<cv::Mat> f = cameras.capture().filtered;
    const auto tm = Clock::now();
    const ms::track::TrackFrame tf = tracker.update(f, t);
    ours.push_back(ms::bench::ms_since(t0));
    ours_track.push_back(ms::bench::ms_since(tm));
    benchmark::DoNotOptimize(tf);
    for (const auto& s : tf.targets) tracked += s.tracked ? 1 : 0;
    frames += 3;
    state.PauseTiming();  // the peer's filtering is not counted
    peer.push_back(time_peer(b, rotated, f, tf, window_px, false));
    peer_angles.push_back(time_peer(b, rotated, f, tf, window_px, true));
    state.ResumeTiming();
    t += 1.0 / 30;
  }
  using ms::bench::median;
  state.counters["median_ms"] = median(ours);  // filters + tracking: the <= 5 ms target
  // The mean also pays each notch filter's full search, every tenth frame.
  double sum = 0;
  for (double v : ours) sum += v;
  state.counters["mean_ms"] = ours.empty() ? 0 : sum / double(ours.size());
  state.counters["track_ms"] = median(ours_track);  // tracking alone
  state.counters["peer_ms"] = median(peer);         // matchTemplate, translation only
  state.counters["peer_angles_ms"] = median(peer_angles);
  state.counters["ratio"] = median(peer_angles) / median(ours_track);
  state.counters["tracked_pct"] = frames ? 100.0 * tracked / frames : 0;
}
BENCHMARK(BM_Track_three_targets_three_views)->Unit(benchmark::kMillisecond)->Iterations(300);

}  // namespace
