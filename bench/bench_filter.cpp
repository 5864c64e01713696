// Filter benchmarks, single thread. The transforms side by side: FFTW3
// (measured plans) against cv::dft at the same optimal sizes, raw and inside
// notch:auto; the default pipeline on the rig's three 640x480 views; and the
// morphology and rank steps against the OpenCV calls they wrap.
#include <benchmark/benchmark.h>
#include <fftw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "bench_timing.h"
#include "multiscope/filter/fft.h"
#include "multiscope/filter/notch.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/filter/rank.h"
#include "multiscope/image/synthetic.h"

namespace ms = multiscope;

namespace {
using Clock = std::chrono::steady_clock;
constexpr double kPi = 3.14159265358979323846;

using multiscope::bench::median;
using multiscope::bench::ms_since;

// A 640x480 view with two gratings of amplitude 20 and sensor noise, as the
// simulator's noisy cameras see it; `seed` varies texture and gratings.
cv::Mat noisy_view(uint64_t seed) {
  const cv::Mat tex = ms::image::random_texture({640, 480}, seed, 2.0, 50, 205);
  cv::Mat f;
  tex.convertTo(f, CV_32F);
  const double periods[2] = {7.3 + seed % 3, 11.7 + seed % 5}, angles[2] = {23.0 + 10 * (seed % 4), 118.0};
  for (int i = 0; i < 2; ++i) {
    const double fx = std::cos(angles[i] * kPi / 180) / periods[i], fy = -std::sin(angles[i] * kPi / 180) / periods[i];
    for (int y = 0; y < f.rows; ++y)
      for (int x = 0; x < f.cols; ++x) f.at<float>(y, x) += float(20 * std::sin(2 * kPi * (fx * x + fy * y)));
  }
  cv::Mat n(f.size(), CV_32F);
  cv::RNG(seed).fill(n, cv::RNG::NORMAL, 0, 3);
  f += n;
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

// Forward + inverse real 2-D transform of one size.
void BM_Fft_forward_inverse(benchmark::State& st) {
  cv::setNumThreads(1);
  const cv::Size size(int(st.range(0)), int(st.range(1)));
  const auto backend = st.range(2) ? ms::filter::FftBackend::opencv : ms::filter::FftBackend::fftw;
  ms::filter::RealFft2d fft(size, backend);
  cv::randu(fft.real(), 0, 255);
  std::vector<double> fwd, inv;
  for (auto _ : st) {
    auto t0 = Clock::now();
    fft.forward();
    fwd.push_back(ms_since(t0));
    t0 = Clock::now();
    fft.inverse();
    inv.push_back(ms_since(t0));
    benchmark::DoNotOptimize(fft.real().data);
  }
  st.counters["forward_ms"] = median(fwd);
  st.counters["inverse_ms"] = median(inv);
  st.SetLabel(ms::filter::backend_name(backend));
}

// notch:auto on one 640x480 view: cold (refresh=1, the peaks searched every
// frame, as on a single image) and steady (the default: the kept peaks
// reused, only the band's columns transformed; the median is such a frame).
void BM_Notch_auto(benchmark::State& st, bool steady) {
  cv::setNumThreads(1);
  const auto backend = st.range(0) ? ms::filter::FftBackend::opencv : ms::filter::FftBackend::fftw;
  const cv::Mat img = noisy_view(1);
  ms::filter::NotchOptions o;
  if (!steady) o.refresh_frames = 1;
  ms::filter::NotchFilter f(o, backend);
  std::vector<ms::filter::SpectralPeak> peaks;
  benchmark::DoNotOptimize(f.apply(img, &peaks));  // plans the transforms
  std::vector<double> t;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    cv::Mat out = f.apply(img, &peaks);
    t.push_back(ms_since(t0));
    benchmark::DoNotOptimize(out.data);
  }
  st.counters["median_ms"] = median(t);
  st.counters["peaks"] = double(peaks.size());
  st.SetLabel(ms::filter::backend_name(backend));
}

// The default pipeline on three views, one Pipeline per camera; `cold`
// searches the peaks on every frame (notch:auto,refresh=1), `rig` uses the
// paper's fixed levels per camera instead of levels:auto.
void BM_Pipeline_three_views(benchmark::State& st, bool cold, bool rig) {
  cv::setNumThreads(1);
  std::vector<cv::Mat> views;
  std::vector<ms::filter::Pipeline> pipes;
  for (uint64_t s = 1; s <= 3; ++s) {
    cv::Mat v = noisy_view(s);
    v.convertTo(v, CV_8U, 0.4 + 0.25 * double(s), 10.0 * double(s));  // three brightnesses
    views.push_back(v);
    const char* levels[3] = {"levels:black=30", "levels:black=30,white=150", "levels:black=30,white=110"};
    std::string text = rig ? std::string(levels[s - 1]) + "|notch:auto|open:3" : ms::filter::kDefaultPipeline;
    if (cold) text.replace(text.find("notch:auto"), 10, "notch:auto,refresh=1");
    pipes.push_back(ms::filter::Pipeline::parse(text));
    benchmark::DoNotOptimize(pipes.back().apply(views.back()));
  }
  std::vector<double> t;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    for (size_t i = 0; i < views.size(); ++i) benchmark::DoNotOptimize(pipes[i].apply(views[i]).data);
    t.push_back(ms_since(t0));
  }
  st.counters["median_ms"] = median(t);
}
void BM_Pipeline_default_three_views(benchmark::State& st, bool cold) { BM_Pipeline_three_views(st, cold, false); }
void BM_Pipeline_rig_three_views(benchmark::State& st, bool cold) { BM_Pipeline_three_views(st, cold, true); }

// A step through the pipeline against the OpenCV call it wraps.
void BM_Step_vs_OpenCV(benchmark::State& st, const char* step, int which) {
  cv::setNumThreads(1);
  const cv::Mat img = noisy_view(2);
  ms::filter::Pipeline p = ms::filter::Pipeline::parse(step);
  const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
  std::vector<double> ours, theirs;
  cv::Mat out;
  for (auto _ : st) {
    auto t0 = Clock::now();
    benchmark::DoNotOptimize(p.apply(img).data);
    ours.push_back(ms_since(t0));
    t0 = Clock::now();
    if (which == 0) cv::morphologyEx(img, out, cv::MORPH_OPEN, k3);
    if (which == 1) cv::medianBlur(img, out, 5);
    if (which == 2) cv::erode(img, out, k3);  // no OpenCV percentile filter: its min for scale
    benchmark::DoNotOptimize(out.data);
    theirs.push_back(ms_since(t0));
  }
  st.counters["median_ms"] = median(ours);
  st.counters["opencv_ms"] = median(theirs);
}
}  // namespace

BENCHMARK(BM_Fft_forward_inverse)
    ->ArgNames({"w", "h", "opencv"})
    ->Args({640, 480, 0})
    ->Args({640, 480, 1})
    ->Args({672, 504, 0})  // notch:auto's padded size with FFTW
    ->Args({672, 504, 1})
    ->Args({720, 540, 0})  // ... and with cv::dft (its optimal size)
    ->Args({720, 540, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Notch_auto, cold, false)->ArgNames({"opencv"})->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Notch_auto, steady, true)->ArgNames({"opencv"})->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pipeline_default_three_views, cold, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pipeline_default_three_views, steady, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pipeline_rig_three_views, cold, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pipeline_rig_three_views, steady, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step_vs_OpenCV, open3, "open:3", 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step_vs_OpenCV, median5, "rank:median,size=5", 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step_vs_OpenCV, rank25_size3, "rank:p=25", 2)->Unit(benchmark::kMillisecond);
