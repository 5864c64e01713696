// multiscope focus: scores a focus stack, given in order, with one focus
// measure (docs/focus.md) and says where it is sharpest, interpolated
// between frames.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "multiscope/common/error.h"
#include "multiscope/focus/measures.h"
#include "multiscope/focus/peak.h"
#include "multiscope/image/grey.h"
#include "quiet_stderr.h"

namespace multiscope::cli {

namespace {

struct FocusArgs {
  std::vector<std::string> images;
  std::string measure = "auto", roi;
  bool json = false;
};

cv::Rect parse_roi(const std::string& s) {
  int x, y, w, h;
  char tail;
  if (std::sscanf(s.c_str(), "%d,%d,%d,%d%c", &x, &y, &w, &h, &tail) != 4)
    throw InputError("--roi: expected X,Y,W,H in pixels, got '" + s + "'");
  if (w <= 0 || h <= 0) throw InputError("--roi: width and height must be positive, got '" + s + "'");
  return {x, y, w, h};
}

void run_focus(const FocusArgs& a) {
  if (a.images.empty()) throw InputError("focus: no image given");
  const focus::Measure measure = focus::resolve(focus::measure_from_string(a.measure));
  focus::Region region;
  if (!a.roi.empty()) region.roi = parse_roi(a.roi);
  std::vector<double> sharpness, index;
  cv::Size size;
  for (const std::string& path : a.images) {
    const cv::Mat img = quietly([&] { return image::read_grey8(path); });
    if (size.empty()) size = img.size();
    if (img.size() != size)
      throw InputError("focus: " + path + " is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                       ", the first image " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                       ": a stack's images must be one size");
    sharpness.push_back(focus::sharpness(img, measure, region));
    index.push_back(double(index.size()));
  }
  const focus::Peak best = focus::interpolate_peak(index, sharpness);
  const std::string& best_file = a.images[size_t(best.index)];
  if (a.json) {
    nlohmann::json frames = nlohmann::json::array();
    for (size_t i = 0; i < a.images.size(); ++i) frames.push_back({{"file", a.images[i]}, {"sharpness", sharpness[i]}});
    const nlohmann::json j = {{"measure", focus::to_string(measure)},
                              {"frames", frames},
                              {"best", {{"index", best.index}, {"file", best_file}, {"position", best.position}}}};
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("%s over %zu frames%s\n", focus::to_string(measure).c_str(), a.images.size(),
              a.roi.empty() ? "" : (", ROI " + a.roi).c_str());
  for (size_t i = 0; i < a.images.size(); ++i)
    std::printf("  %3zu %14.6g %s%s\n", i, sharpness[i], a.images[i].c_str(), int(i) == best.index ? "  <- best" : "");
  std::printf("sharpest: frame %d (%s), peak at %.3f\n", best.index, best_file.c_str(), best.position);
}

}  // namespace

void add_focus_command(CLI::App& app) {
  auto a = std::make_shared<FocusArgs>();
  CLI::App* c = app.add_subcommand("focus", "Score a focus stack (images in order) and find its sharpest frame");
  c->add_option("IMAGE", a->images, "The stack's images, in order (one size)");
  c->add_option("--measure", a->measure,
                "auto (default: normalized_tenengrad, the same for any exposure), normalized_variance, tenengrad, "
                "variance_of_laplacian, brenner or normalized_tenengrad");
  c->add_option("--roi", a->roi, "Score only this region: X,Y,W,H in pixels, inside every image");
  c->add_flag("--json", a->json, "Print one JSON object");
  c->callback([a] { run_focus(*a); });
}

}  // namespace multiscope::cli
