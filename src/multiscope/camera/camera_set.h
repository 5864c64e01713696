#pragma once
// A rig's cameras as the vision reads them: each a named frame source with
// its own noise-exclusion pipeline, read together one frame per camera. A
// camera's pipeline can be replaced between frames (the GUI changes the
// black/white references while the system runs). rig::open_rig_cameras
// builds one from a rig's config; this class knows no rig and no simulator.
//
// A camera given a reopen function survives its device failing: the failure
// takes only that camera down, the capture reports it (which camera, why)
// while the others keep delivering, and the camera is reopened on a worker
// thread, with backoff, until it is back. Without one, a failure ends the
// capture as it always did.
#include <chrono>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "multiscope/camera/frame_source.h"
#include "multiscope/filter/pipeline.h"

namespace multiscope::camera {

// Opens a camera's source again; throws (InputError or RuntimeFailure) while
// the camera is still away. It runs on a worker thread, never at the same
// time as another attempt for the same camera.
using ReopenFn = std::function<std::unique_ptr<FrameSource>()>;

// A failed camera is tried again first_delay_s after it failed, then twice
// as long after each failed attempt, up to max_delay_s.
struct ReconnectPolicy {
  double first_delay_s = 0.5;
  double max_delay_s = 8.0;
};

struct CameraStatus {
  bool live = true;          // its frame is in this capture
  bool changed = false;      // it went down, or came back, in this capture
  std::string error;         // why it went down, naming the camera ("" while live)
  std::string reopen_error;  // why the last attempt to reopen it failed (the camera is still away)
  uint64_t failures = 0;     // how often it went down
  uint64_t reconnects = 0;   // how often it came back
  double down_s = 0;         // how long it has been down (0 while live)
  SourceStats stats;         // frames delivered, dropped and incomplete, over all its openings
};

struct CameraCapture {
  std::vector<Frame> raw;         // as the sources gave them, with sequence, time and stage
  std::vector<cv::Mat> filtered;  // after each camera's pipeline: what tracking sees
  // One per camera. A camera that is down has an empty image in `raw` and
  // `filtered` (never a stale frame passed off as new).
  std::vector<CameraStatus> status;
  size_t live() const;  // cameras whose frame is here
};

class CameraSet {
 public:
  struct Camera {
    std::string name;
    std::unique_ptr<FrameSource> source;  // may be null with `reopen`: the camera starts down
    filter::Pipeline pipeline;
    ReopenFn reopen{};  // set: a RuntimeFailure of this camera takes only it down
  };
  // InputError when there is no camera, one has neither source nor reopen
  // function, or the policy's delays are not positive and ordered.
  explicit CameraSet(std::vector<Camera> cameras, ReconnectPolicy policy = {});
  // Waits for reopen attempts in flight (bounded by the sources' own timeouts).
  ~CameraSet();
  CameraSet(CameraSet&&) noexcept;
  CameraSet& operator=(CameraSet&&) noexcept;

  size_t count() const { return cameras_.size(); }
  const std::string& name(int camera) const { return at(camera).name; }
  // RuntimeFailure while the camera is down.
  const FrameSource& source(int camera) const;
  // As of the last read.
  const CameraStatus& status(int camera) const;

  // One frame per camera, each through its pipeline; nothing once any
  // camera's source has ended. Errors as FrameSource::read, naming the
  // camera, except a RuntimeFailure of a camera that can be reopened: that
  // camera is down in the capture's status, and the others are read.
  std::optional<CameraCapture> read();
  // As read(), but a source that has ended is a RuntimeFailure naming it.
  CameraCapture capture();

  // InputError naming the camera, or the pipeline's step and argument; the
  // old pipeline stays when the text is bad.
  void set_pipeline(int camera, const std::string& text);
  std::string pipeline(int camera) const { return at(camera).pipeline.text(); }

 private:
  using Clock = std::chrono::steady_clock;
  // A camera's reconnection: its status, the attempt in flight and the next.
  struct Link {
    CameraStatus status;
    std::future<std::unique_ptr<FrameSource>> pending;
    bool attempting = false;  // `pending` is a reopen attempt (not the closing of the failed source)
    Clock::time_point down_since, next_try;
    double delay_s = 0;
    SourceStats past;  // of its earlier openings
  };
  const Camera& at(int camera) const;
  void go_down(size_t k, const std::string& why);
  void try_reopen(size_t k);
  std::vector<Camera> cameras_;
  std::vector<Link> links_;
  ReconnectPolicy policy_;
  std::string ended_;  // the camera whose source ended, for capture()'s message
};

}  // namespace multiscope::camera
