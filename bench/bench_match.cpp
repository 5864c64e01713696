// Matcher benchmarks, single thread, side by side with cv::matchTemplate
// (TM_CCOEFF_NORMED + minMaxLoc) on the same images in the same process.
// Each case reports its median time and the ratio matchTemplate / ours.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "multiscope/image/synthetic.h"
#include "multiscope/match/corr_kernel.h"
#include "multiscope/match/ncc_search.h"
#include "multiscope/match/rotated_score.h"
#include "multiscope/match/template_variant.h"

namespace ms = multiscope;

namespace {
using Clock = std::chrono::steady_clock;

struct Scene {
  cv::Mat image, model;
};

// A smooth texture; the model is a 128x128 patch of it, placed into the scene
// at a known pose (angle 0 for translation cases).
Scene make_scene(cv::Size size, double angle_deg) {
  const cv::Mat tex = ms::image::random_texture({900, 900}, 42, 2.5);
  Scene s;
  s.model = tex(cv::Rect(386, 386, 128, 128)).clone();
  s.image = ms::image::place(tex, size, 449.5, 449.5, size.width * 0.55 + 0.3, size.height * 0.45 + 0.6, angle_deg);
  return s;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double opencv_ms(const Scene& s) {
  static std::map<std::pair<int, int>, double> cache;  // per image size
  const auto key = std::make_pair(s.image.cols, s.image.rows);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  std::vector<double> t;
  cv::Mat res;
  for (int i = 0; i < 15; ++i) {
    const auto t0 = Clock::now();
    cv::matchTemplate(s.image, s.model, res, cv::TM_CCOEFF_NORMED);
    double mx;
    cv::Point loc;
    cv::minMaxLoc(res, nullptr, &mx, nullptr, &loc);
    benchmark::DoNotOptimize(loc);
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  return cache[key] = median(t);
}

void report(benchmark::State& st, const std::vector<double>& ms_times, const Scene& s) {
  const double ours = median(ms_times), cv_ms = opencv_ms(s);
  st.counters["median_ms"] = ours;
  st.counters["matchTemplate_ms"] = cv_ms;
  st.counters["x_faster"] = cv_ms / ours;
  st.SetLabel(ms::match::best_corr_sums_name());
}

void BM_OpenCV_matchTemplate(benchmark::State& st) {
  cv::setNumThreads(1);
  const Scene s = make_scene({int(st.range(0)), int(st.range(1))}, 0);
  cv::Mat res;
  for (auto _ : st) {
    cv::matchTemplate(s.image, s.model, res, cv::TM_CCOEFF_NORMED);
    double mx;
    cv::Point loc;
    cv::minMaxLoc(res, nullptr, &mx, nullptr, &loc);
    benchmark::DoNotOptimize(loc);
  }
}

void BM_Multiscope_find(benchmark::State& st) {
  cv::setNumThreads(1);
  const bool rotate = st.range(2) != 0;
  const Scene s = make_scene({int(st.range(0)), int(st.range(1))}, rotate ? 37.0 : 0.0);
  ms::match::ModelOptions mo;
  ms::match::SearchOptions so;
  if (rotate) mo.angles = so.angles = {-180, 180};
  const auto model = ms::match::NccModel::create(s.model, {}, mo);
  std::vector<double> t;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    auto found = ms::match::find_matches(model, s.image, so);
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    benchmark::DoNotOptimize(found);
    if (found.empty()) st.SkipWithError("no match found");
  }
  report(st, t, s);
}

void BM_Multiscope_model_build(benchmark::State& st) {
  cv::setNumThreads(1);
  const Scene s = make_scene({512, 512}, 0);
  ms::match::ModelOptions mo;
  mo.angles = {-180, 180};
  std::vector<double> t;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    auto m = ms::match::NccModel::create(s.model, {}, mo);
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    benchmark::DoNotOptimize(m);
  }
  st.counters["median_ms"] = median(t);
}
}  // namespace

BENCHMARK(BM_OpenCV_matchTemplate)->Args({512, 512})->Args({640, 480})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Multiscope_find)
    ->ArgNames({"w", "h", "rot180"})
    ->Args({512, 512, 0})
    ->Args({640, 480, 0})
    ->Args({512, 512, 1})
    ->Args({640, 480, 1})
    ->Unit(benchmark::kMillisecond);
// The final score of a turned match (a 252x160 masked model, the high
// zoom's IC): one pass of RotatedScorer against rotating the model with
// cv::warpAffine (rotate_model) and scoring it (exact_ncc).
void BM_Score_turned_match(benchmark::State& st) {
  cv::setNumThreads(1);
  const cv::Mat tex = ms::image::random_texture({640, 480}, 7, 2.5);
  cv::Mat values, mask(160, 252, CV_8U, cv::Scalar(255));
  tex(cv::Rect(200, 160, 252, 160)).convertTo(values, CV_32F);
  cv::rectangle(mask, cv::Rect(0, 0, 252, 12), cv::Scalar(0), cv::FILLED);
  const double cx = 125.5, cy = 79.5, angle = 35.4, x = 320.3, y = 240.6;
  const ms::match::RotatedScorer scorer(values, mask, cx, cy);
  std::vector<double> ours, stored;
  for (auto _ : st) {
    auto t0 = Clock::now();
    benchmark::DoNotOptimize(scorer.ncc(angle, tex, x, y));
    ours.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    t0 = Clock::now();
    const ms::match::RotatedModel rm = ms::match::rotate_model(values, mask, cx, cy, angle);
    benchmark::DoNotOptimize(
        ms::match::exact_ncc(rm, tex, int(std::lround(x - rm.center_x)), int(std::lround(y - rm.center_y))));
    stored.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  st.counters["median_ms"] = median(ours);
  st.counters["rotate_then_score_ms"] = median(stored);
  st.counters["ratio"] = median(stored) / median(ours);
}
BENCHMARK(BM_Score_turned_match)->Unit(benchmark::kMillisecond)->MinTime(0.5);

BENCHMARK(BM_Multiscope_model_build)->Unit(benchmark::kMillisecond)->MinTime(1.0);

BENCHMARK_MAIN();
