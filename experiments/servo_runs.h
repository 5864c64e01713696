#pragma once
// Selective field of view (the paper's Fig. 11) from seeded random starts:
// the IC placed anywhere in the low-zoom field that the stage can bring to
// the centre, at a random angle; the stage starts at its origin; the task
// finds the part in the low zoom, tracks it and centres it in the high zoom.
// Scored against the simulator's truth, not only the vision's own residual.
#include <functional>
#include <string>
#include <vector>

#include "multiscope/control/selective_fov.h"
#include "world.h"

namespace multiscope::experiments {

struct ServoRunsOptions {
  int runs = 20;
  control::ServoOptions servo;  // tolerance 0.5 px of the high zoom by default
  std::function<void(int done, int total)> progress;
};

struct ServoRun {
  cv::Point2d start_um;  // the part's plate position (the stage starts at 0)
  double angle_deg = 0;
  bool succeeded = false;
  std::string reason;
  double time_s = 0;  // stage clock
  int frames = 0;
  double residual_px = 0, residual_um = 0;            // as the vision measured it
  double true_residual_px = 0, true_residual_um = 0;  // the simulator's truth
  std::vector<cv::Point2d> path_um;
};

struct ServoRunsResult {
  std::string rig;
  int runs = 0, succeeded = 0;
  double median_time_s = 0, max_time_s = 0;
  double max_residual_px = 0, max_residual_um = 0;            // over succeeded runs, vision
  double max_true_residual_px = 0, max_true_residual_um = 0;  // over succeeded runs, truth
  cv::Rect2d start_region_um;                                 // where starts were drawn
  std::vector<ServoRun> list;
};

ServoRunsResult run_servo(const ExperimentRig& rig, const ServoRunsOptions& options = {});

// One selective-FOV run of `model` in `scene`, the stage starting at the
// origin; the part to centre is the scene's part `part` (for the truth).
ServoRun servo_once(const ExperimentRig& rig, const track::TargetModel& model, const sim::Scene& scene, size_t part,
                    const control::ServoOptions& options);

}  // namespace multiscope::experiments
