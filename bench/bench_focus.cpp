// Focus measure benchmarks, single thread: each measure on a 640x480 frame
// (whole frame, and through a mask of half its pixels) beside the usual
// OpenCV spelling of a focus score, cv::Laplacian + cv::meanStdDev (the
// variance of the Laplacian), timed in the same loop. Target: <= 0.3 ms per
// frame. Reports the medians and the ratio OpenCV / ours.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_timing.h"
#include "multiscope/focus/measures.h"
#include "multiscope/image/synthetic.h"
#include "multiscope/match/corr_kernel.h"

namespace {

namespace focus = multiscope::focus;
using Clock = std::chrono::steady_clock;

using multiscope::bench::median;
using multiscope::bench::ms_since;

// range(0): the measure (index into all_measures()); range(1): 1 = through a mask.
void BM_Focus_measure_640x480(benchmark::State& st) {
  cv::setNumThreads(1);
  const cv::Mat frame = multiscope::image::random_texture({640, 480}, 7, 2.0, 40, 215);
  const focus::Measure m = focus::all_measures().at(size_t(st.range(0)));
  focus::Region region;
  if (st.range(1)) {  // an ellipse over half the frame, as a target's ROI would be
    region.mask = cv::Mat::zeros(frame.size(), CV_8U);
    cv::ellipse(region.mask, {320, 240}, {255, 191}, 20, 0, 360, 255, cv::FILLED);
  }
  std::vector<double> ours, opencv;
  cv::Mat lap;
  for (auto _ : st) {
    auto t0 = Clock::now();
    const double s = focus::sharpness(frame, m, region);
    ours.push_back(ms_since(t0));
    benchmark::DoNotOptimize(s);
    t0 = Clock::now();
    cv::Laplacian(frame, lap, CV_16S, 1);
    cv::Scalar mean, sd;
    cv::meanStdDev(lap, mean, sd, region.mask);
    opencv.push_back(ms_since(t0));
    benchmark::DoNotOptimize(sd);
  }
  st.counters["median_ms"] = median(ours);
  st.counters["laplacian_meanstddev_ms"] = median(opencv);
  st.counters["x_faster"] = median(opencv) / median(ours);
  st.SetLabel(focus::to_string(m) + (st.range(1) ? " masked" : "") +
              (multiscope::match::use_avx2_fma() ? " avx2" : " portable"));
}

}  // namespace

BENCHMARK(BM_Focus_measure_640x480)
    ->ArgNames({"measure", "masked"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}})
    ->Unit(benchmark::kMillisecond);
