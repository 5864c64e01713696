#pragma once
// Focus on the simulator (docs/focus.md): autofocus on an IC's top from
// seeded random starts within +-500 um of its focus, the part found by the
// tracker; a z sweep's depth from focus and all-in-focus image, the IC's top
// and the plate measured against the truth; and the paper's Table 2 again
// with the parts in focus.
//
// The stage is the rig's, with its z travel reaching 1 mm below the plate's
// focus: the rig's own starts at z = 0, the plate in focus (the simulator's
// z = 0 is where it renders as it always has), so neither starts below the
// IC's focus by more than 300 um nor a sweep that brackets the plate's
// focus would fit in it.
#include <functional>
#include <string>
#include <vector>

#include "multiscope/focus/autofocus.h"
#include "multiscope/focus/depth_from_focus.h"
#include "table2.h"
#include "world.h"

namespace multiscope::experiments {

struct FocusExperimentOptions {
  int runs = 20;
  double start_range_um = 500;   // starts uniform within the IC top's focus +- this
  double below_plate_um = 1000;  // the stage's z travel reaches this far below the plate's focus
  focus::AutofocusOptions autofocus;
  double sweep_from_um = -150, sweep_to_um = 450, sweep_step_um = 20;
  focus::DepthOptions depth;
  bool table2 = true;  // Table 2 at z = 0 and in focus
  std::function<void(int done, int total)> progress;
};

struct FocusRunResult {
  double start_z_um = 0;
  bool succeeded = false;
  std::string reason;
  double z_um = 0, error_um = 0;  // against the truth: the top's focus in the high zoom
  int frames = 0;
  double time_s = 0;  // stage clock
};

struct FocusHeight {
  std::string surface;  // "IC top", "plate"
  std::string view;
  double measured_um = 0, truth_um = 0, error_um = 0;
  double map_median_um = 0;  // the median of the height map's pixels there
};

struct FocusExperimentResult {
  std::string rig;
  double truth_z_um = 0;  // where the IC's top is in focus (high zoom)
  std::vector<FocusRunResult> runs;
  int succeeded = 0;
  double max_error_um = 0, median_error_um = 0;
  double median_frames = 0, max_frames = 0;
  double median_time_s = 0, max_time_s = 0;

  std::vector<double> sweep_z_um;
  double sweep_time_s = 0;
  std::vector<FocusHeight> heights;  // the high zoom's
  double valid_fraction = 0;         // of the high zoom's height map
  // The high zoom's maps and images: height (CV_32F, NaN where none),
  // confidence, all-in-focus, and the single frame of the sweep nearest the
  // plate's focus (the rig's home).
  focus::DepthMap map;
  cv::Mat single_frame;
  double single_frame_z_um = 0;

  bool table2_run = false;
  double table2_z_um = 0;  // the stage's z, found by autofocus on one of its parts
  Table2Result table2_at_zero, table2_in_focus;
};

FocusExperimentResult run_focus(const ExperimentRig& rig, const FocusExperimentOptions& options = {});

}  // namespace multiscope::experiments
