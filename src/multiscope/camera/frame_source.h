#pragma once
// Camera sources: one interface for an image sequence or video file (OpenCV
// imread / VideoCapture), a live device (V4L2, GenICam), frames held in
// memory and the simulator's cameras. A frame carries its sequence number,
// its timestamp and, where the source knows it, where the stage was.
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>

namespace multiscope::camera {

struct Frame {
  cv::Mat image;          // 8-bit grey
  uint64_t sequence = 0;  // 0, 1, 2, ... per source (the simulator's: its frame index)
  double timestamp_s = 0;
  // Where the stage was (x, y, z um) when the frame was taken, when the
  // source itself knows: the simulator, a replayed recording.
  std::optional<cv::Point3d> stage_um;
  std::optional<double> exposure_s;  // when the source knows it (a replayed recording)
};

// What a source can say about itself; fields it does not know stay empty.
struct SourceInfo {
  std::string kind;                         // "file", "video", "device", "memory", "sim", "aravis", "replay", ...
  std::string id;                           // path, device id or name
  std::string model;                        // a camera's vendor and model, when it says
  cv::Size size_px;                         // 0x0 until known
  std::string pixel_format;                 // as delivered before conversion to grey ("Mono8", "BGR8", ...)
  double frame_rate_hz = 0;                 // 0 when unknown
  std::optional<double> exposure_us, gain;  // as set now
  std::optional<std::pair<double, double>> exposure_us_range, gain_range;
};

// Frames delivered, and lost on the way (a device's dropped or incomplete buffers).
struct SourceStats {
  uint64_t delivered = 0, dropped = 0, incomplete = 0;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame, or nothing at the end of a finite source. Throws
  // InputError on a frame that cannot be decoded (a corrupt file) and
  // RuntimeFailure when a device fails or is gone.
  virtual std::optional<Frame> read() = 0;
  virtual std::string describe() const = 0;
  virtual SourceInfo info() const;
  virtual SourceStats stats() const { return {}; }
};

// Opens "file:PATTERN" (a printf-style pattern such as frames/low_%04d.png,
// read from index 0 on, or one image file), "video:PATH", "device:N" (V4L2)
// or "aravis:DEVICE_ID[?options]" (a GenICam camera, aravis_source.h).
// Throws InputError for a missing file or device, a bad option or an
// unknown kind; RuntimeFailure when a device is there but fails.
std::unique_ptr<FrameSource> open_source(const std::string& spec, double frames_per_s = 30.0);

}  // namespace multiscope::camera
