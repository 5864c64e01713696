#pragma once
// A filter pipeline: steps applied in order, written on one line as
//   levels:black=30,white=150|notch:auto|open:3
// (steps separated by '|', a step's arguments after ':' separated by ',').
// The same text configures each camera of a rig. docs/filter.md lists every
// step and argument.
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "multiscope/filter/fft.h"
#include "multiscope/filter/peaks.h"

namespace multiscope::filter {

// The pipeline a camera gets when nothing else is said.
inline constexpr const char* kDefaultPipeline = "levels:auto|notch:auto|open:3";

// What one step did to one image.
struct StepReport {
  std::string step;                 // the step's text
  double ms = 0;                    // wall time
  std::vector<SpectralPeak> peaks;  // notch: the peaks it removed
};

struct Step {
  std::string name;  // e.g. "open"
  std::string text;  // as written, blanks trimmed
  std::function<cv::Mat(const cv::Mat&, StepReport&)> run;
};

// Move-only: steps such as notch keep FFT plans for the last image size, so
// one Pipeline serves one camera (or thread) at a time.
class Pipeline {
 public:
  Pipeline() = default;  // no steps: the identity
  Pipeline(Pipeline&&) = default;
  Pipeline& operator=(Pipeline&&) = default;
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Blank text is the identity. Throws InputError naming the step (and its
  // position) and the argument for unknown steps, unknown or bad arguments,
  // empty steps and unreadable mask files.
  // `planning` is for the notch steps' FFTs (fft.h).
  static Pipeline parse(const std::string& text, FftPlanning planning = FftPlanning::measure);

  // Runs every step on an image (any type image::to_grey8 accepts) and
  // returns the 8-bit result; `report` gets one entry per step.
  cv::Mat apply(const cv::Mat& image, std::vector<StepReport>* report = nullptr);

  const std::vector<Step>& steps() const { return steps_; }
  std::string text() const;  // the steps' texts joined by '|'

 private:
  std::vector<Step> steps_;
};

// The step names, in the order docs/filter.md documents them.
const std::vector<std::string>& step_names();

}  // namespace multiscope::filter
