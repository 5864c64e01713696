#pragma once
// Frames held in memory as a source: footage decoded once and replayed (a
// benchmark's, a test's), optionally looping. Timestamps follow the rate.
#include <vector>

#include "multiscope/camera/frame_source.h"

namespace multiscope::camera {

class MemorySource : public FrameSource {
 public:
  // InputError when `frames` is empty or a frame is not 8-bit grey.
  MemorySource(std::vector<cv::Mat> frames, std::string name, bool loop = false, double frames_per_s = 30.0);
  std::optional<Frame> read() override;
  std::string describe() const override { return "memory:" + name_; }
  SourceInfo info() const override;
  SourceStats stats() const override { return {next_, 0, 0}; }

 private:
  std::vector<cv::Mat> frames_;
  std::string name_;
  bool loop_;
  double fps_;
  uint64_t next_ = 0;
};

}  // namespace multiscope::camera
