#include "multiscope/filter/pipeline.h"

#include <chrono>

#include "multiscope/common/error.h"
#include "multiscope/filter/args.h"
#include "multiscope/filter/steps.h"
#include "multiscope/image/grey.h"

namespace multiscope::filter {

Pipeline Pipeline::parse(const std::string& text, FftPlanning planning) {
  Pipeline p;
  if (trim(text).empty()) return p;
  const std::vector<std::string> parts = split(text, '|');
  for (size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].empty()) throw InputError("pipeline: step " + std::to_string(i + 1) + " is empty in '" + text + "'");
    p.steps_.push_back(parse_step(parts[i], int(i + 1), planning));
  }
  return p;
}

cv::Mat Pipeline::apply(const cv::Mat& image, std::vector<StepReport>* report) {
  using Clock = std::chrono::steady_clock;
  cv::Mat cur = image::to_grey8(image, "pipeline input");
  if (report) report->clear();
  for (Step& s : steps_) {
    StepReport r;
    r.step = s.text;
    const auto t0 = Clock::now();
    cur = s.run(cur, r);
    r.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (report) report->push_back(std::move(r));
  }
  return steps_.empty() ? cur.clone() : cur;
}

std::string Pipeline::text() const {
  std::string t;
  for (const Step& s : steps_) t += (t.empty() ? "" : "|") + s.text;
  return t;
}

}  // namespace multiscope::filter
