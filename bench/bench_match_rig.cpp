// The paper's own case on the realistic rig: the IC's low-zoom model (taught
// as the experiments teach it) searched over -180..180 in a 640x480 low-zoom
// frame (rendered with the rig's noise, through its camera's pipeline), at
// min score 30, 50 and 70; and the search that finds nothing (the IC turned
// by 90 degrees, translation only), which re-acquisition pays while the part
// is out of view. Single thread; the peer is cv::matchTemplate's translation
// on the same frame.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "bench_timing.h"
#include "experiments/world.h"
#include "multiscope/match/ncc_search.h"

namespace ex = multiscope::experiments;
namespace ms = multiscope;

namespace {
using Clock = std::chrono::steady_clock;

using multiscope::bench::median;
using multiscope::bench::ms_since;

using multiscope::bench::stats_counters;

struct RigScene {
  ms::track::TargetModel model;
  cv::Mat turned_35, turned_90;  // low-zoom frames, the IC at 35 and at 90 degrees
};

const RigScene& rig_scene() {
  static const RigScene s = [] {
    RigScene r;
    ex::RigSetup setup;
    setup.rig = "realistic";
    setup.calibrate = ex::Calibrate::no;
    const ex::ExperimentRig rig = ex::make_rig(setup);
    r.model = ex::teach_part(rig, ex::ic_part(7, {0, 0}, 0).spec);
    for (const double a : {35.0, 90.0}) {
      ms::camera::CameraSet cams = ex::sim_cameras(rig, ex::simulator_with(rig, {ex::ic_part(7, {120, -80}, a)}),
                                                   [] { return ms::stage::StagePosition{}; });
      (a == 35.0 ? r.turned_35 : r.turned_90) = ex::capture_views(cams)[0];
    }
    return r;
  }();
  return s;
}

double peer_ms(const cv::Mat& image, const cv::Mat& model) {
  std::vector<double> t;
  cv::Mat res;
  for (int i = 0; i < 9; ++i) {
    const auto t0 = Clock::now();
    cv::matchTemplate(image, model, res, cv::TM_CCOEFF_NORMED);
    double mx;
    cv::Point loc;
    cv::minMaxLoc(res, nullptr, &mx, nullptr, &loc);
    benchmark::DoNotOptimize(loc);
    t.push_back(ms_since(t0));
  }
  return median(t);
}

// rot180 = 1: the IC at 35 degrees, searched over -180..180 (found = 1 when
// the best match is at 35 +- 1 degree); rot180 = 0: the IC at 90 degrees,
// searched at angle 0 only, which must find nothing.
void BM_Rig_low_zoom_ic(benchmark::State& st) {
  cv::setNumThreads(1);
  const RigScene& r = rig_scene();
  const ms::match::NccModel& model = *r.model.per_view[0];
  const bool rotate = st.range(0) != 0;
  const cv::Mat& image = rotate ? r.turned_35 : r.turned_90;
  ms::match::SearchOptions so;
  if (rotate) so.angles = {-180, 180};
  so.min_score = double(st.range(1));
  std::vector<double> t;
  bool ok = true;
  ms::match::SearchStats stats;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    auto found = ms::match::find_matches(model, image, so, &stats);
    t.push_back(ms_since(t0));
    ok = ok &&
         (rotate ? !found.empty() && std::abs(ms::match::wrap_deg(found[0].angle_deg - 35.0)) <= 1.0 : found.empty());
    benchmark::DoNotOptimize(found);
  }
  static std::map<bool, double> peer;  // the same frame and model for every min score
  if (!peer.count(rotate)) peer[rotate] = peer_ms(image, model.image());
  st.counters["median_ms"] = median(t);
  st.counters["matchTemplate_ms"] = peer[rotate];
  st.counters["x_faster"] = peer[rotate] / median(t);
  st.counters["found"] = ok ? 1 : 0;
  stats_counters(st, stats);
  st.SetLabel(std::to_string(model.width()) + "x" + std::to_string(model.height()) +
              (rotate ? " model, -180..180" : " model, no match"));
}
}  // namespace

BENCHMARK(BM_Rig_low_zoom_ic)
    ->ArgNames({"rot180", "min"})
    ->Args({1, 30})
    ->Args({1, 50})
    ->Args({1, 70})
    ->Args({0, 30})
    ->Args({0, 50})
    ->Unit(benchmark::kMillisecond);
