#pragma once
// The paper's selective field of view (Fig. 11), out of the user's loop:
// find the chosen part in the low-zoom view, track it in every view, and drive
// the stage (visual servoing in stage micrometres, from the fused estimate,
// within the speed limit) until the part sits in the centre of the
// high-zoom view, within a tolerance and stable; then report.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "multiscope/stage/stage.h"
#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::control {

struct ServoOptions {
  double tolerance_px = 0.5;  // in the high-zoom view
  int stable_frames = 3;      // consecutive frames within tolerance, stage at rest
  double gain = 1.0;          // share of the error commanded per frame
  double speed_um_s = 1000;   // never above the stage's limit
  double frame_interval_s = 1.0 / 30;
  double timeout_s = 60;    // stage clock
  int acquire_frames = 10;  // frames to find the part before giving up
};

struct ServoResult {
  bool succeeded = false;
  std::string reason;  // why not, when it failed
  double time_s = 0;   // stage clock, from start to centred
  int frames = 0;
  std::vector<cv::Point2d> path_um;  // stage positions, one per frame
  double residual_px = 0;            // final, in the high-zoom view
  double residual_um = 0;
};

// How the loop meets the world: frames now, time passing, the stage.
struct ServoIO {
  std::function<std::vector<cv::Mat>()> capture;
  std::function<void(double dt_s)> wait;  // simulated: advance the stage clock; real: sleep
  stage::Stage* stage = nullptr;
  // Optional: where the stage was when the frames capture() last returned
  // were taken. A camera and a networked stage run on their own clocks, so
  // the position read after a capture may be newer than the frame; moves are
  // then planned from the frame's own position, or they overshoot by the lag.
  std::function<std::optional<stage::StagePosition>()> frame_stage;
};

// Centres `target` of the tracker in view `high_view`. The tracker must have
// the target added (acquired by it from the lowest zoom).
ServoResult center_target(track::MultiViewTracker& tracker, int target, int high_view, ServoIO& io,
                          const ServoOptions& options = {});

// A sine trajectory for the tracking experiment: amplitude * sin(2 pi t / period).
struct SineTrajectory {
  double amplitude_um = 500;
  double period_s = 4;
  cv::Point2d axis{1, 0};
  cv::Point2d offset_um{0, 0};
  cv::Point2d at(double t_s) const;
};

}  // namespace multiscope::control
