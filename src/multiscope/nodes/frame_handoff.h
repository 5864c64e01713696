#pragma once
// The newest filtered frames (and the raw ones they came from), handed from the vision node's camera loop to
// its task thread: the loop publishes every frame set, the task waits for
// one newer than the last it used. Wait and cancel share one lock, so a
// cancel never slips between the task's check and its wait.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "multiscope/camera/camera_set.h"
#include "multiscope/camera/frame_source.h"
#include "multiscope/stage/stage.h"

namespace multiscope::nodes {

class FrameHandoff {
 public:
  struct Frames {
    std::shared_ptr<const std::vector<cv::Mat>> views;
    std::shared_ptr<const std::vector<camera::Frame>> raw;  // the cameras' frames before their pipelines
    uint64_t frame = 0;
    stage::StagePosition stage;  // where the stage was when they were taken
    // When the stage node sent the newest word the node had of the devices' state as they were taken (Unix ns;
    // 0: unknown): frames rendered from that state (the simulator's) show nothing newer.
    std::int64_t state_unix_ns = 0;
  };
  // The loop's side: copies of the views (the loop reuses its buffers).
  void publish(const std::vector<cv::Mat>& views, uint64_t frame, stage::StagePosition stage,
               const std::vector<camera::Frame>& raw = {}, std::int64_t state_unix_ns = 0);
  // The task's side: the first set newer than `after`; nothing once
  // cancel() was called; RuntimeFailure when none comes within `timeout`.
  std::optional<Frames> wait_newer(uint64_t after, std::chrono::milliseconds timeout);
  void cancel();
  bool cancelled() const;
  // The newest set's number (0 before the first).
  uint64_t latest_frame() const;
  // Forgets the frames and the cancel: a new task starts from the next set.
  void reset();

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::optional<Frames> latest_;
  bool cancelled_ = false;
};

// A set as the cameras' capture (for focus::FocusIO): each raw frame stamped with the stage's position
// where its source did not stamp it.
camera::CameraCapture to_capture(const FrameHandoff::Frames& f);

}  // namespace multiscope::nodes
