// Simulator benchmarks, single thread: a triple of 640x480 views of the
// `paper` and `realistic` rigs with two ICs and the gripper, the stage
// following the paper's Table 3 sine (1000 um) at z = 0, and the same with
// the stage's z at the ICs' top (300 um: the plate and the gripper out of
// focus, blurred whole). Target: <= 10 ms per triple, so the simulator can
// feed a GUI at 30 fps or more. Reports the median.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>

#include "multiscope/sim/microscope.h"

namespace {

namespace sim = multiscope::sim;
using Clock = std::chrono::steady_clock;

sim::Scene two_ics_and_gripper() {
  sim::Scene s;
  s.seed = 3;
  sim::PlacedPart a, b;
  a.x_um = -420, a.y_um = 180, a.angle_deg = 20, a.spec.seed = 1;
  b.x_um = 520, b.y_um = -260, b.angle_deg = -35, b.spec.seed = 2;
  s.parts = {a, b};
  sim::Gripper g;
  g.x_um = -1100, g.y_um = -700, g.angle_deg = 10;
  s.gripper = g;
  return s;
}

double median_of(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

const char* const kPresets[] = {"paper", "realistic"};

void BM_Sim_render_triple(benchmark::State& st) {
  cv::setNumThreads(1);
  const sim::MicroscopeSimulator simulator(sim::optics_preset(kPresets[st.range(0)]), two_ics_and_gripper());
  std::vector<double> t;
  uint64_t frame = 0;
  for (auto _ : st) {
    const cv::Point2d stage(500.0 * std::sin(0.05 * double(frame)), 0.0);
    const auto t0 = Clock::now();
    auto views = simulator.render(stage, frame++);
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    benchmark::DoNotOptimize(views);
  }
  st.counters["median_ms"] = median_of(t);
  st.SetLabel(kPresets[st.range(0)]);
}

// The stage's z at the ICs' top: every view blurs its whole plate as well.
void BM_Sim_render_triple_focused_on_top(benchmark::State& st) {
  cv::setNumThreads(1);
  const sim::MicroscopeSimulator simulator(sim::optics_preset("realistic"), two_ics_and_gripper());
  std::vector<double> t;
  uint64_t frame = 0;
  for (auto _ : st) {
    const cv::Point3d stage(500.0 * std::sin(0.05 * double(frame)), 0.0, 300.0);
    const auto t0 = Clock::now();
    auto views = simulator.render(stage, frame++);
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    benchmark::DoNotOptimize(views);
  }
  st.counters["median_ms"] = median_of(t);
}

// The stage beyond the cached travel: the plate is warped directly.
void BM_Sim_render_triple_uncached(benchmark::State& st) {
  cv::setNumThreads(1);
  const sim::MicroscopeSimulator simulator(sim::optics_preset("realistic"), two_ics_and_gripper());
  std::vector<double> t;
  uint64_t frame = 0;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    auto views = simulator.render({8000, 0}, frame++);
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    benchmark::DoNotOptimize(views);
  }
  st.counters["median_ms"] = median_of(t);
}

void BM_Sim_construct(benchmark::State& st) {
  cv::setNumThreads(1);
  std::vector<double> t;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    sim::MicroscopeSimulator simulator(sim::optics_preset(kPresets[st.range(0)]), two_ics_and_gripper());
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    benchmark::DoNotOptimize(simulator);
  }
  st.counters["median_ms"] = median_of(t);
  st.SetLabel(kPresets[st.range(0)]);
}

}  // namespace

BENCHMARK(BM_Sim_render_triple)->ArgName("realistic")->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sim_render_triple_focused_on_top)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sim_render_triple_uncached)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sim_construct)->ArgName("realistic")->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
