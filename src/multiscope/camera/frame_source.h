#pragma once
// Camera sources: one interface for the simulated camera, an image sequence
// or video file (OpenCV imread / VideoCapture) and a live device (OpenCV
// VideoCapture on V4L2). A frame carries its sequence number and timestamp.
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace multiscope::camera {

struct Frame {
  cv::Mat image;          // 8-bit grey
  uint64_t sequence = 0;  // 0, 1, 2, ... per source
  double timestamp_s = 0;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame, or nothing at the end of a finite source. Throws
  // InputError on a frame that cannot be read (a corrupt file, a device gone).
  virtual std::optional<Frame> read() = 0;
  virtual std::string describe() const = 0;
};

// Opens "file:PATTERN" (a printf-style pattern such as frames/low_%04d.png,
// read from index 0 on, or one image file), "video:PATH" or "device:N".
// Throws InputError for a missing file or device, or an unknown kind.
std::unique_ptr<FrameSource> open_source(const std::string& spec, double frames_per_s = 30.0);

// The cameras of a rig, read together as one set per step.
class RigFrameSource {
 public:
  virtual ~RigFrameSource() = default;
  // One frame per camera, or nothing when any camera's source has ended.
  virtual std::optional<std::vector<Frame>> read() = 0;
  virtual size_t cameras() const = 0;
};

// Independent per-camera sources read in lockstep.
class IndependentCameras : public RigFrameSource {
 public:
  explicit IndependentCameras(std::vector<std::unique_ptr<FrameSource>> sources);
  std::optional<std::vector<Frame>> read() override;
  size_t cameras() const override { return sources_.size(); }

 private:
  std::vector<std::unique_ptr<FrameSource>> sources_;
};

}  // namespace multiscope::camera
