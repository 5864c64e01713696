#pragma once
// The paper's Table 3 and Fig. 15: a one-axis stage follows a sine of
// 1000 um stroke, ten times; both parts are tracked in all three views; each
// view's "moving distance" is how far a part moves in its pixels for the
// 1000 um stroke, and the ratios between views must match the magnifications.
#include <string>
#include <vector>

#include "world.h"

namespace multiscope::experiments {

struct Table3Options {
  double stroke_um = 1000;  // peak to peak, along stage x
  int cycles = 10;
  double period_s = 4;  // peak speed pi * stroke / period = 785 um/s < 1 mm/s
  double frame_rate_hz = 30;
  cv::Point3d part_a{-480, 330, 90};  // plate pose: both stay inside the high zoom all the way
  cv::Point3d part_b{520, -300, 80};
  bool keep_samples = true;  // per-frame samples for the plot
  std::function<void(int done, int total)> progress;
};

struct Table3Sample {
  double t_s = 0;
  double stage_command_um = 0;   // the sine sent to the stage
  double stage_um = 0;           // the stage's own position readout
  std::vector<double> along_px;  // per view: part A's position along the motion direction (NaN: lost)
};

struct Table3View {
  std::string name;
  double zoom = 0;
  double moving_distance_px = 0;  // px per stroke, from a line fit of position against the stage readout
  double peak_to_peak_px = 0;     // measured extremes of part A along the motion
  double ratio = 0;               // to view 0
  double expected_ratio = 0;      // from the vision's geometry
  double ratio_error_pct = 0;
  double fit_rms_px = 0;               // residual of the line fit (tracking noise + stage lag)
  double true_moving_distance_px = 0;  // the simulator's optics (scoring only)
  int frames = 0;
  int lost_frames = 0;  // frames where a part inside the view was not found there
  double paper_moving_distance_px = 0;
};

struct Table3Result {
  std::string rig;
  bool calibrated = false;
  int frames = 0;
  double max_error_um = 0;  // fused estimate against the truth, worst over targets and frames
  std::vector<Table3View> views;
  std::vector<Table3Sample> samples;
};

Table3Result run_table3(const ExperimentRig& rig, const Table3Options& options = {});

}  // namespace multiscope::experiments
