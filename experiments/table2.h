#pragma once
// The paper's Table 2: two parts recognised in every view, and the distance
// between them in each view's pixels. The distances must scale as the views'
// magnifications: the ratio to the low zoom's distance is compared with the
// ratio the rig's geometry (calibrated, on a realistic rig) predicts.
#include <string>
#include <vector>

#include "world.h"

namespace multiscope::experiments {

struct Table2Options {
  // The two parts' plate poses (um, deg): both must lie wholly inside the
  // high-zoom view. The paper's parts were ~1840 um apart (127.764 px at x1.0).
  cv::Point3d part_a{-900, 280, 90};
  cv::Point3d part_b{860, -230, 75};
  int frames = 10;  // frames averaged (each with its own sensor noise)
  // The stage's z, for the table and for teaching the parts' models: 0 is
  // the plate in focus; the parts' top is in focus at its height (300 um,
  // experiment focus measures the table there).
  double stage_z_um = 0;
};

struct Table2View {
  std::string name;
  double zoom = 0;         // nominal, from the paper's 1.0 : 1.5 : 3.0
  int frames = 0;          // frames where both parts were found in this view
  double distance_px = 0;  // mean over those frames
  double distance_std_px = 0;
  double true_distance_px = 0;  // from the simulator's truth (scoring only)
  double ratio = 0;             // distance_px / distance_px of view 0
  double expected_ratio = 0;    // from the vision's geometry
  double ratio_error_pct = 0;   // (ratio / expected_ratio - 1) * 100
  double true_ratio = 0;        // of the simulator's optics
  double paper_distance_px = 0;
  double paper_ratio = 0;
};

struct Table2Result {
  std::string rig;
  bool calibrated = false;
  double true_distance_um = 0;
  double measured_distance_um = 0;  // fused, mean over frames
  std::vector<Table2View> views;
};

Table2Result run_table2(const ExperimentRig& rig, const Table2Options& options = {});

}  // namespace multiscope::experiments
