// One target through 640x480 footage made from real photographs
// (tests/track/photo_sequence.h: a textured part turning by up to 60 degrees
// under gain flicker, noise and a burst of defocus), as `multiscope track`
// runs it: track::SequenceTracker's update per frame, one thread. Beside it
// the peer a lab would write with OpenCV: cv::matchTemplate
// (TM_CCOEFF_NORMED) over the same window (the model plus the tracker's
// search radius on each side, around where the tracker found the part), once
// per degree of the same +-8 degree angle window (templates rotated
// beforehand, not timed); no sub-pixel, no mask. ratio = peer / ours.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "bench_timing.h"
#include "multiscope/track/sequence_tracker.h"
#include "track/photo_sequence.h"

namespace ms = multiscope;

namespace {
using Clock = std::chrono::steady_clock;

using multiscope::bench::median;

void BM_SequenceTrack_one_target_640x480(benchmark::State& state) {
  cv::setNumThreads(1);
  static std::map<int, std::optional<ms::testing::PhotoSequence>> made;  // each sequence built once
  const int which = int(state.range(0));
  if (!made.count(which)) made[which] = ms::testing::photo_sequence(which);
  const std::optional<ms::testing::PhotoSequence>& seq = made[which];
  if (!seq) {
    state.SkipWithError("the test photographs are absent: run `make testdata` (scripts/fetch-test-data.sh)");
    return;
  }
  const ms::testing::PhotoSequence& q = *seq;
  ms::match::ModelOptions mo;
  mo.angles = {-180, 180};
  const ms::match::NccModel model = ms::match::NccModel::create(q.frames[0](q.init_box), {}, mo);
  const ms::track::SequenceTrackerOptions opt;
  const ms::track::SequencePose start{q.init_box.x + (q.init_box.width - 1) / 2.0,
                                      q.init_box.y + (q.init_box.height - 1) / 2.0, 0};
  // The peer's templates: the model image turned by every whole degree it may need.
  std::map<int, cv::Mat> rotated;
  const cv::Mat src = model.image();
  for (int a = -80; a <= 80; ++a) {
    const cv::Mat r = cv::getRotationMatrix2D(cv::Point2f((src.cols - 1) / 2.f, (src.rows - 1) / 2.f), a, 1.0);
    cv::warpAffine(src, rotated[a], r, src.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  }
  std::optional<ms::track::SequenceTracker> tracker;
  std::vector<double> ours, peer;
  size_t i = 0;
  int found = 0, frames = 0;
  ms::track::SequenceStep last;
  for (auto _ : state) {
    if (i == 0) {
      state.PauseTiming();
      tracker.emplace(model, opt, start);
      last = {true, false, start.x_px, start.y_px, 0, 100, 0};
      state.ResumeTiming();
    }
    const auto t0 = Clock::now();
    const ms::track::SequenceStep s = tracker->update(q.frames[i], double(i) / 30);
    ours.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    benchmark::DoNotOptimize(s);
    found += s.found ? 1 : 0;
    ++frames;
    // The peer over the window the tracker searched around its last result.
    state.PauseTiming();
    const auto p0 = Clock::now();
    const int w = model.width() + 2 * int(opt.window_px), h = model.height() + 2 * int(opt.window_px);
    const cv::Rect roi = cv::Rect(int(last.x_px) - w / 2, int(last.y_px) - h / 2, w, h) &
                         cv::Rect(0, 0, q.frames[i].cols, q.frames[i].rows);
    const int a0 = int(std::lround(last.angle_deg)), aw = int(opt.angle_window_deg);
    for (int a = a0 - aw; a <= a0 + aw; ++a) {
      const cv::Mat& t = rotated.at(std::clamp(a, -80, 80));
      if (roi.width < t.cols || roi.height < t.rows) continue;
      cv::Mat res;
      cv::matchTemplate(q.frames[i](roi), t, res, cv::TM_CCOEFF_NORMED);
      double mx;
      cv::Point loc;
      cv::minMaxLoc(res, nullptr, &mx, nullptr, &loc);
      benchmark::DoNotOptimize(loc);
    }
    peer.push_back(std::chrono::duration<double, std::milli>(Clock::now() - p0).count());
    last = s;
    i = (i + 1) % q.frames.size();
    state.ResumeTiming();
  }
  double sum = 0;
  for (double v : ours) sum += v;
  state.counters["median_ms"] = median(ours);  // the <= 1 ms per 640x480 frame target
  state.counters["mean_ms"] = ours.empty() ? 0 : sum / double(ours.size());
  state.counters["max_ms"] = ours.empty() ? 0 : *std::max_element(ours.begin(), ours.end());
  state.counters["peer_ms"] = median(peer);
  state.counters["ratio"] = median(peer) / median(ours);
  state.counters["found_pct"] = frames ? 100.0 * found / frames : 0;
  state.SetLabel(q.name);
}
BENCHMARK(BM_SequenceTrack_one_target_640x480)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(450);

}  // namespace
