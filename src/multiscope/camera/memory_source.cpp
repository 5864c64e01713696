#include "multiscope/camera/memory_source.h"

#include "multiscope/common/error.h"

namespace multiscope::camera {

MemorySource::MemorySource(std::vector<cv::Mat> frames, std::string name, bool loop, double frames_per_s)
    : frames_(std::move(frames)), name_(std::move(name)), loop_(loop), fps_(frames_per_s) {
  if (frames_.empty()) throw InputError("memory:" + name_ + ": no frames");
  if (!(fps_ > 0)) throw InputError("memory:" + name_ + ": frame rate must be positive");
  for (size_t i = 0; i < frames_.size(); ++i)
    if (frames_[i].type() != CV_8UC1 || frames_[i].empty())
      throw InputError("memory:" + name_ + ": frame " + std::to_string(i) + " is not an 8-bit grey image");
}

std::optional<Frame> MemorySource::read() {
  if (!loop_ && next_ >= frames_.size()) return std::nullopt;
  Frame f;
  f.image = frames_[size_t(next_ % frames_.size())];
  f.sequence = next_;
  f.timestamp_s = double(next_) / fps_;
  ++next_;
  return f;
}

SourceInfo MemorySource::info() const {
  SourceInfo i;
  i.kind = "memory";
  i.id = name_;
  i.size_px = frames_.front().size();
  i.pixel_format = "Mono8";
  i.frame_rate_hz = fps_;
  return i;
}

}  // namespace multiscope::camera
