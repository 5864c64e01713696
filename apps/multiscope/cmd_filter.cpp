// multiscope filter: run a noise-exclusion pipeline on one image
// (docs/filter.md).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "filter_json.h"
#include "multiscope/common/error.h"
#include "multiscope/filter/histogram.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/image/grey.h"
#include "quiet_stderr.h"

namespace multiscope::cli {

namespace {
struct FilterArgs {
  std::string pipeline = filter::kDefaultPipeline, in, out;
  int repeat = 1;
  bool json = false;
};

void run_filter(const FilterArgs& a) {
  if (a.repeat < 1) throw InputError("--repeat: must be at least 1");
  // One image: FFTW's quick planning beats its measured plans here.
  filter::Pipeline p =
      filter::Pipeline::parse(a.pipeline, a.repeat > 1 ? filter::FftPlanning::measure : filter::FftPlanning::estimate);
  const cv::Mat img = quietly([&] { return image::read_grey8(a.in); });
  std::vector<std::vector<filter::StepReport>> runs(a.repeat);
  cv::Mat out;
  for (auto& r : runs) out = p.apply(img, &r);
  bool written = false;
  try {
    written = quietly([&] { return cv::imwrite(a.out, out); });
  } catch (const cv::Exception& e) {
    throw InputError(a.out + ": cannot write image (" + e.err + ")");
  }
  if (!written) throw InputError(a.out + ": cannot write image (unknown extension or unwritable path)");

  // Per step, the median over the runs.
  const std::vector<filter::StepReport>& last = runs.back();
  std::vector<double> step_ms(last.size());
  for (size_t i = 0; i < last.size(); ++i) {
    std::vector<double> t;
    for (const auto& r : runs) t.push_back(r[i].ms);
    std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
    step_ms[i] = t[t.size() / 2];
  }
  double total = 0;
  for (double t : step_ms) total += t;
  const filter::HistogramStats before = filter::compute_histogram(img).stats;
  const filter::HistogramStats after = filter::compute_histogram(out).stats;
  if (a.json) {
    nlohmann::json steps = nlohmann::json::array();
    for (size_t i = 0; i < last.size(); ++i) {
      nlohmann::json s{{"step", last[i].step}, {"ms", step_ms[i]}};
      if (last[i].step.rfind("notch", 0) == 0) s["peaks"] = peaks_json(last[i].peaks);
      steps.push_back(s);
    }
    std::cout << nlohmann::json{{"pipeline", p.text()},      {"input", a.in},
                                {"output", a.out},           {"steps", steps},
                                {"total_ms", total},         {"before", stats_json(before)},
                                {"after", stats_json(after)}}
                     .dump()
              << "\n";
    return;
  }
  std::printf("%s -> %s (%dx%d), pipeline '%s'\n", a.in.c_str(), a.out.c_str(), img.cols, img.rows, p.text().c_str());
  for (size_t i = 0; i < last.size(); ++i) {
    std::printf("  %-40s %8.3f ms", last[i].step.c_str(), step_ms[i]);
    if (last[i].step.rfind("notch", 0) == 0) std::printf("  %zu peaks removed", last[i].peaks.size());
    std::printf("\n");
  }
  std::printf("  total %.3f ms%s\n", total, a.repeat > 1 ? " (median per step)" : "");
  for (const auto& [name, s] : {std::pair{"before", before}, std::pair{"after", after}})
    std::printf("  %-6s mean %6.2f std %6.2f min %3d p1 %3d p50 %3d p99 %3d max %3d\n", name, s.mean, s.std, s.min,
                s.p1, s.p50, s.p99, s.max);
}
}  // namespace

void add_filter_command(CLI::App& app) {
  auto a = std::make_shared<FilterArgs>();
  CLI::App* c = app.add_subcommand("filter", "Run a noise-exclusion pipeline on an image (docs/filter.md)");
  c->add_option("--pipeline", a->pipeline, std::string("Pipeline text (default ") + filter::kDefaultPipeline + ")");
  c->add_option("IN", a->in, "Input image")->required();
  c->add_option("OUT", a->out, "Output image (8-bit grey; the extension picks the format)")->required();
  c->add_option("--repeat", a->repeat, "Run N times; step times are medians (default 1)");
  c->add_flag("--json", a->json, "Print one JSON object");
  c->callback([a] { run_filter(*a); });
}

}  // namespace multiscope::cli
