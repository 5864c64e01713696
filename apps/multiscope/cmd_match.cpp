// multiscope match: find a model in an image (the CLI contract in README.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "multiscope/common/error.h"
#include "multiscope/image/grey.h"
#include "multiscope/match/ncc_search.h"
#include "quiet_stderr.h"

namespace multiscope::cli {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

cv::Rect parse_region(const std::string& s) {
  int x, y, w, h;
  char tail;
  if (std::sscanf(s.c_str(), "%d,%d,%d,%d%c", &x, &y, &w, &h, &tail) != 4)
    throw InputError("region: expected X,Y,W,H in pixels, got '" + s + "'");
  if (w <= 0 || h <= 0) throw InputError("region: width and height must be positive");
  return {x, y, w, h};
}

struct MatchArgs {
  std::string model, image, mask, angles = "0:0", scales = "1:1", region, save_model;
  double min_score = 50, max_overlap = 0.5;
  int max_results = 1, repeat = 1, top_level = -1;
  bool json = false, no_subpixel = false;
};

void run_match(const MatchArgs& a) {
  match::SearchOptions so;
  so.angles = match::parse_angle_range(a.angles, "--angles");
  so.scales = match::parse_scale_range(a.scales, "--scales");
  so.min_score = a.min_score;
  so.max_results = a.max_results;
  so.max_overlap = a.max_overlap;
  so.top_level = a.top_level;
  so.subpixel = !a.no_subpixel;
  if (!a.region.empty()) so.region = parse_region(a.region);
  if (a.repeat < 1) throw InputError("--repeat: must be at least 1");

  const auto read = [](const std::string& path) { return quietly([&] { return image::read_grey8(path); }); };
  const cv::Mat img = read(a.image);
  const auto t0 = Clock::now();
  match::NccModel model = [&] {
    if (match::NccModel::looks_like_model_file(a.model)) {
      if (!a.mask.empty()) throw InputError("--mask: a saved model file carries its own mask");
      return match::NccModel::load(a.model);
    }
    const cv::Mat src = read(a.model);
    const cv::Mat mask = a.mask.empty() ? cv::Mat() : read(a.mask);
    match::ModelOptions mo;
    mo.angles = so.angles;
    mo.scales = so.scales;
    return match::NccModel::create(src, mask, mo);
  }();
  const double model_ms = ms_since(t0);
  if (!a.save_model.empty()) model.save(a.save_model);

  std::vector<match::Match> found;
  std::vector<double> times;
  for (int i = 0; i < a.repeat; ++i) {
    const auto t1 = Clock::now();
    found = match::find_matches(model, img, so);
    times.push_back(ms_since(t1));
  }
  std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
  const double search_ms = times[times.size() / 2];

  if (a.json) {
    nlohmann::json j;
    j["matches"] = nlohmann::json::array();
    for (const auto& m : found)
      j["matches"].push_back(
          {{"x", m.x}, {"y", m.y}, {"angle", m.angle_deg}, {"scale", m.scale}, {"score", m.score}, {"r", m.r}});
    j["model_ms"] = model_ms;
    j["search_ms"] = search_ms;
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("model %dx%d from %s, built in %.2f ms; search %.3f ms (median of %d)\n", model.width(), model.height(),
              a.model.c_str(), model_ms, search_ms, a.repeat);
  if (found.empty()) std::printf("no match with score >= %.1f\n", so.min_score);
  for (size_t i = 0; i < found.size(); ++i)
    std::printf("#%zu  x %9.3f  y %9.3f  angle %8.3f deg  scale %.5f  score %7.3f  r %.5f\n", i + 1, found[i].x,
                found[i].y, found[i].angle_deg, found[i].scale, found[i].score, found[i].r);
}
}  // namespace

void add_match_command(CLI::App& app) {
  auto a = std::make_shared<MatchArgs>();
  CLI::App* c = app.add_subcommand("match", "Find a model image in an image (normalised correlation)");
  c->add_option("--model", a->model, "Model: an image file, or a model file saved with --save-model")->required();
  c->add_option("--image", a->image, "Image to search")->required();
  c->add_option("--mask", a->mask, "Model mask image: non-zero = model pixel");
  c->add_option("--angles", a->angles, "Angle range MIN:MAX in degrees, counter-clockwise (default 0:0)");
  c->add_option("--scales", a->scales, "Scale range MIN:MAX searched with the angles, e.g. 0.9:1.1 (default 1:1)");
  c->add_option("--min-score", a->min_score, "Minimum score in percent, eq. 3.5 (default 50)");
  c->add_option("--max-results", a->max_results, "Maximum number of matches (default 1)");
  c->add_option("--max-overlap", a->max_overlap, "Maximum overlap of two matches' boxes, 0..1 (default 0.5)");
  c->add_option("--region", a->region,
                "Where the model centre may lie: X,Y,W,H in image pixels (it must admit a placement of the model)");
  c->add_option("--top-level", a->top_level, "Top pyramid level (default: automatic)");
  c->add_flag("--no-subpixel", a->no_subpixel, "Report the pixel-grid pose only");
  c->add_option("--repeat", a->repeat, "Run the search N times; search_ms is the median (default 1)");
  c->add_option("--save-model", a->save_model, "Write the model file (versioned) to this path");
  c->add_flag("--json", a->json, "Print one JSON object");
  c->callback([a] { run_match(*a); });
}

}  // namespace multiscope::cli
