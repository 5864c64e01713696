// Matcher benchmarks on real photographs (bench_match.cpp has the synthetic
// texture), single thread, side by side with cv::matchTemplate
// (TM_CCOEFF_NORMED + minMaxLoc, translation only) on the same image in the
// same process: median_ms is ours, matchTemplate_ms the peer's, x_faster the
// ratio. found = 1 when the best match lies within 1 px and 1 degree of the
// truth. Skipped, saying so, when the photographs are absent (`make testdata`).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_timing.h"
#include "multiscope/match/corr_kernel.h"
#include "multiscope/match/ncc_search.h"
#include "photo_scenes.h"

namespace ms = multiscope;
namespace mb = multiscope::bench;

namespace {
using Clock = std::chrono::steady_clock;

using multiscope::bench::median;
using multiscope::bench::ms_since;

using multiscope::bench::stats_counters;

// The photographs of the table in docs/match.md: a 128x128 model each.
struct PhotoCase {
  const char* label;
  const char* dir;
  const char* name;
  cv::Size size;  // the photograph cut to this size from `at`
  cv::Point at;
  cv::Rect model;
};
const PhotoCase kPhotoCases[] = {
    {"camera 512x512 (skimage)", mb::kSkimageDir, "camera.png", {512, 512}, {0, 0}, {190, 60, 128, 128}},
    {"astronaut 512x512 (skimage)", mb::kSkimageDir, "astronaut.png", {512, 512}, {0, 0}, {170, 50, 128, 128}},
    {"baboon 512x512 (opencv)", mb::kOpenCvDir, "baboon.jpg", {512, 512}, {0, 0}, {192, 192, 128, 128}},
    {"motorcycle 640x480 (skimage)",
     mb::kSkimageDir,
     "motorcycle_left.png",
     {640, 480},
     {50, 10},
     {256, 176, 128, 128}},
    {"graffiti 640x480 (opencv)", mb::kOpenCvDir, "graf1.png", {640, 480}, {80, 80}, {256, 176, 128, 128}},
};

// The case's scene: the photograph turned by 37 degrees (or not) about the
// model's centre, which lands at (0.55 w + 0.3, 0.45 h + 0.6), noise sigma 2.
mb::PhotoScene case_scene(const PhotoCase& c, bool rotate) {
  const cv::Mat p = mb::photo(c.dir, c.name, c.size, c.at);
  return mb::photo_scene(p, c.model, c.size, c.size.width * 0.55 + 0.3, c.size.height * 0.45 + 0.6,
                         rotate ? 37.0 : 0.0);
}

double peer_ms(const cv::Mat& image, const cv::Mat& model, int runs = 9) {
  static std::map<std::pair<const uchar*, const uchar*>, double> cache;  // scenes are built once per process
  const auto key = std::make_pair(image.data, model.data);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  std::vector<double> t;
  cv::Mat res;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = Clock::now();
    cv::matchTemplate(image, model, res, cv::TM_CCOEFF_NORMED);
    double mx;
    cv::Point loc;
    cv::minMaxLoc(res, nullptr, &mx, nullptr, &loc);
    benchmark::DoNotOptimize(loc);
    t.push_back(ms_since(t0));
  }
  return cache[key] = median(t);
}

bool found_truth(const std::vector<ms::match::Match>& found, const mb::PhotoScene& s) {
  return !found.empty() && std::hypot(found[0].x - s.x, found[0].y - s.y) <= 1.0 &&
         std::abs(ms::match::wrap_deg(found[0].angle_deg - s.angle_deg)) <= 1.0;
}

// The search timed with the model built once, beside cv::matchTemplate on
// the same scene; found = 1 when the best match is the truth.
void search_once_built(benchmark::State& st, const mb::PhotoScene& s, bool rotate, double min_score) {
  ms::match::ModelOptions mo;
  ms::match::SearchOptions so;
  if (rotate) mo.angles = so.angles = {-180, 180};
  so.min_score = min_score;
  const auto model = ms::match::NccModel::create(s.model, {}, mo);
  std::vector<double> t;
  bool ok = true;
  ms::match::SearchStats stats;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    auto found = ms::match::find_matches(model, s.image, so, &stats);
    t.push_back(ms_since(t0));
    ok = ok && found_truth(found, s);
    benchmark::DoNotOptimize(found);
  }
  const double ours = median(t), peer = peer_ms(s.image, s.model);
  st.counters["median_ms"] = ours;
  st.counters["matchTemplate_ms"] = peer;
  st.counters["x_faster"] = peer / ours;
  st.counters["found"] = ok ? 1 : 0;
  stats_counters(st, stats);
}

const mb::PhotoScene& cached_scene(int which, bool rotate) {
  static std::map<std::pair<int, bool>, mb::PhotoScene> scenes;
  auto it = scenes.find({which, rotate});
  if (it == scenes.end())
    it = scenes.emplace(std::make_pair(which, rotate), case_scene(kPhotoCases[which], rotate)).first;
  return it->second;
}

// Search only (the model is built once): photo, rotation (0 = translation,
// 1 = -180..180), min score.
void BM_Photo_find(benchmark::State& st) {
  cv::setNumThreads(1);
  const PhotoCase& c = kPhotoCases[st.range(0)];
  const bool rotate = st.range(1) != 0;
  const mb::PhotoScene& s = cached_scene(int(st.range(0)), rotate);
  if (s.image.empty()) {
    st.SkipWithError("photograph absent: run `make testdata`");
    return;
  }
  search_once_built(st, s, rotate, double(st.range(2)));
  st.SetLabel(c.label);
}

// Scale searched with the angle: the 128x128 model made for 0.9..1.1 and
// -180..180, the scene the photograph turned by 37 degrees and scaled by
// 1.05 (min score 50); beside it, in the same loop, the unscaled model on the
// unscaled scene of the same photograph (BM_Photo_find's). ratio = scaled /
// unscaled: the target is <= 3.
void BM_Photo_find_scaled(benchmark::State& st) {
  cv::setNumThreads(1);
  const PhotoCase& c = kPhotoCases[st.range(0)];
  const mb::PhotoScene& plain = cached_scene(int(st.range(0)), true);
  if (plain.image.empty()) {
    st.SkipWithError("photograph absent: run `make testdata`");
    return;
  }
  const cv::Mat p = mb::photo(c.dir, c.name, c.size, c.at);
  const double cx = c.size.width * 0.55 + 0.3, cy = c.size.height * 0.45 + 0.6;
  const double sx = c.model.x + (c.model.width - 1) / 2.0, sy = c.model.y + (c.model.height - 1) / 2.0;
  cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(float(sx), float(sy)), 37.0, 1.05);
  m.at<double>(0, 2) += cx - sx;
  m.at<double>(1, 2) += cy - sy;
  cv::Mat scaled;
  cv::warpAffine(p, scaled, m, c.size, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  ms::match::ModelOptions mo, mo1;
  mo.angles = mo1.angles = {-180, 180};
  mo.scales = {0.9, 1.1};
  ms::match::SearchOptions so, so1;
  so.angles = so1.angles = {-180, 180};
  so.scales = {0.9, 1.1};
  so.min_score = so1.min_score = double(st.range(1));
  const auto model = ms::match::NccModel::create(plain.model, {}, mo);
  const auto model1 = ms::match::NccModel::create(plain.model, {}, mo1);
  std::vector<double> t, t1;
  bool ok = true;
  ms::match::SearchStats stats;
  for (auto _ : st) {
    auto t0 = Clock::now();
    auto found = ms::match::find_matches(model, scaled, so, &stats);
    t.push_back(ms_since(t0));
    ok = ok && !found.empty() && std::abs(found[0].scale / 1.05 - 1) <= 0.001 &&
         std::hypot(found[0].x - cx, found[0].y - cy) <= 1.0;
    st.PauseTiming();
    t0 = Clock::now();
    benchmark::DoNotOptimize(ms::match::find_matches(model1, plain.image, so1));
    t1.push_back(ms_since(t0));
    st.ResumeTiming();
  }
  st.counters["median_ms"] = median(t);
  st.counters["unscaled_ms"] = median(t1);
  st.counters["ratio"] = median(t) / median(t1);
  st.counters["found"] = ok ? 1 : 0;
  stats_counters(st, stats);
  st.SetLabel(c.label);
}

// ITK's registration pair: the central 100x100 patch of the fixed brain
// slice, found in the moving image turned by ITK's 10 degrees (our -10) and
// shifted (13, 16) (rot180 = 1), or shifted (13, 17) only (rot180 = 0).
void BM_Photo_find_itk(benchmark::State& st) {
  cv::setNumThreads(1);
  const bool rotate = st.range(0) != 0;
  static const cv::Mat fixed = mb::photo(mb::kItkDir, "BrainProtonDensitySliceBorder20.png");
  static const cv::Mat turned = mb::photo(mb::kItkDir, "BrainProtonDensitySliceR10X13Y17.png");
  static const cv::Mat shifted = mb::photo(mb::kItkDir, "BrainProtonDensitySliceShifted13x17y.png");
  if (fixed.empty() || turned.empty() || shifted.empty()) {
    st.SkipWithError("ITK images absent: run `make testdata`");
    return;
  }
  const cv::Rect box((fixed.cols - 100) / 2, (fixed.rows - 100) / 2, 100, 100);
  mb::PhotoScene s;
  s.model = fixed(box).clone();
  s.image = rotate ? turned : shifted;
  // ITK's transform (tests/match/real_images_test.cpp): about the image centre (110.5, 128.5).
  const double px = box.x + 49.5 - 110.5, py = box.y + 49.5 - 128.5;
  const double a = rotate ? 0.174582 : 0.0, c = std::cos(a), sn = std::sin(a);
  s.x = c * px - sn * py + 110.5 + (rotate ? 13.0002 : 13.0);
  s.y = sn * px + c * py + 128.5 + (rotate ? 16.0007 : 17.0);
  s.angle_deg = -a * 180.0 / 3.14159265358979323846;
  search_once_built(st, s, rotate, double(st.range(1)));
  st.SetLabel("brain 100x100 in 221x257 (ITK)");
}

// Model building over -180..180 for the 128x128 model of the first photograph.
void BM_Photo_model_build(benchmark::State& st) {
  cv::setNumThreads(1);
  const mb::PhotoScene& s = cached_scene(int(st.range(0)), true);
  if (s.image.empty()) {
    st.SkipWithError("photograph absent: run `make testdata`");
    return;
  }
  ms::match::ModelOptions mo;
  mo.angles = {-180, 180};
  std::vector<double> t;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    auto m = ms::match::NccModel::create(s.model, {}, mo);
    t.push_back(ms_since(t0));
    benchmark::DoNotOptimize(m);
  }
  st.counters["median_ms"] = median(t);
  st.SetLabel(kPhotoCases[st.range(0)].label);
}

// Large photographs: a 1280x881 cut of OpenCV's aloeL.jpg, and a 4096x3000
// mosaic of nine photographs at their own resolution.
cv::Mat mosaic_4096x3000() {
  struct Tile {
    const char* dir;
    const char* name;
  };
  const Tile tiles[9] = {{mb::kOpenCvDir, "aloeL.jpg"},        {mb::kSkimageDir, "retina.jpg"},
                         {mb::kOpenCvDir, "ela_original.jpg"}, {mb::kSkimageDir, "hubble_deep_field.jpg"},
                         {mb::kOpenCvDir, "graf1.png"},        {mb::kSkimageDir, "motorcycle_left.png"},
                         {mb::kOpenCvDir, "starry_night.jpg"}, {mb::kOpenCvDir, "leuvenA.jpg"},
                         {mb::kSkimageDir, "coffee.png"}};
  cv::Mat out(3000, 4096, CV_8UC1);
  for (int i = 0; i < 9; ++i) {
    const int x0 = 4096 * (i % 3) / 3, x1 = 4096 * (i % 3 + 1) / 3, y0 = 1000 * (i / 3), y1 = y0 + 1000;
    const cv::Mat t = mb::photo(tiles[i].dir, tiles[i].name, {x1 - x0, y1 - y0});
    if (t.empty()) return {};
    t.copyTo(out(cv::Rect(x0, y0, x1 - x0, y1 - y0)));
  }
  return out;
}

const mb::PhotoScene& large_scene(int which) {
  static const mb::PhotoScene scenes[2] = {
      [] {
        const cv::Mat p = mb::photo(mb::kOpenCvDir, "aloeL.jpg", {1280, 881});
        return mb::photo_scene(p, {440, 290, 400, 300}, p.size(), 700.3, 380.6, 23.0);
      }(),
      [] {
        const cv::Mat p = mosaic_4096x3000();
        return mb::photo_scene(p, {200, 300, 848, 446}, p.size(), 2100.3, 1600.6, 23.0);
      }()};
  return scenes[which];
}

// One-shot use (teach a part, search once): the model over -180..180 built
// and searched once, min score 50; the peer is matchTemplate's translation.
void BM_Photo_build_and_search_once(benchmark::State& st) {
  cv::setNumThreads(1);
  const mb::PhotoScene& s = large_scene(int(st.range(0)));
  if (s.image.empty()) {
    st.SkipWithError("photograph absent: run `make testdata`");
    return;
  }
  ms::match::ModelOptions mo;
  ms::match::SearchOptions so;
  mo.angles = so.angles = {-180, 180};
  std::vector<double> t, build;
  bool ok = true;
  ms::match::SearchStats stats;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    const auto model = ms::match::NccModel::create(s.model, {}, mo);
    build.push_back(ms_since(t0));
    auto found = ms::match::find_matches(model, s.image, so, &stats);
    t.push_back(ms_since(t0));
    ok = ok && found_truth(found, s);
    benchmark::DoNotOptimize(found);
  }
  const double ours = median(t), peer = peer_ms(s.image, s.model, st.range(0) == 0 ? 5 : 1);
  st.counters["median_ms"] = ours;
  st.counters["build_ms"] = median(build);
  st.counters["matchTemplate_ms"] = peer;
  st.counters["x_faster"] = peer / ours;
  st.counters["found"] = ok ? 1 : 0;
  stats_counters(st, stats);
  st.SetLabel(st.range(0) == 0 ? "400x300 in 1280x881 (aloeL)" : "848x446 in 4096x3000 (mosaic)");
}

// A search that finds nothing: translation only, the part turned by 90
// degrees (outside the range), min score 50. The 2560x1920 image is the
// 640x480 scene with the photographs of the mosaic around it.
void BM_Photo_no_match(benchmark::State& st) {
  cv::setNumThreads(1);
  const bool big = st.range(0) != 0;
  static const mb::PhotoScene small = case_scene(kPhotoCases[3], false);
  if (small.image.empty()) {
    st.SkipWithError("photograph absent: run `make testdata`");
    return;
  }
  static const cv::Mat turned = [] {
    const cv::Mat p = mb::photo(kPhotoCases[3].dir, kPhotoCases[3].name, {640, 480}, kPhotoCases[3].at);
    return mb::photo_scene(p, kPhotoCases[3].model, {640, 480}, 352.3, 216.6, 90.0).image;
  }();
  static const cv::Mat large = [] {
    cv::Mat m = mosaic_4096x3000();
    if (m.empty()) return m;
    m = m(cv::Rect(0, 0, 2560, 1920)).clone();
    turned.copyTo(m(cv::Rect(960, 720, 640, 480)));
    return m;
  }();
  const cv::Mat& image = big ? large : turned;
  if (image.empty()) {
    st.SkipWithError("photograph absent: run `make testdata`");
    return;
  }
  const auto model = ms::match::NccModel::create(small.model);
  ms::match::SearchOptions so;
  std::vector<double> t;
  size_t n = 0;
  ms::match::SearchStats stats;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    auto found = ms::match::find_matches(model, image, so, &stats);
    t.push_back(ms_since(t0));
    n += found.size();
    benchmark::DoNotOptimize(found);
  }
  const double ours = median(t), peer = peer_ms(image, small.model, big ? 3 : 9);
  st.counters["median_ms"] = ours;
  st.counters["matchTemplate_ms"] = peer;
  st.counters["x_faster"] = peer / ours;
  st.counters["matches"] = double(n) / double(std::max<size_t>(1, t.size()));
  stats_counters(st, stats);
  st.SetLabel(big ? "2560x1920" : "640x480");
}
}  // namespace

BENCHMARK(BM_Photo_find)
    ->ArgNames({"photo", "rot180", "min"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}, {30, 50, 80}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Photo_find_scaled)
    ->ArgNames({"photo", "min"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {50}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Photo_find_itk)
    ->ArgNames({"rot180", "min"})
    ->ArgsProduct({{0, 1}, {30, 50, 80}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Photo_model_build)->ArgNames({"photo"})->Arg(0)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_Photo_build_and_search_once)->ArgNames({"large"})->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Photo_no_match)->ArgNames({"big"})->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
