#pragma once
// The paper's recognition-against-rotation figure (Fig. 16): the IC turned to
// 20 seeded random angles and swept 0..359 deg in 1 deg steps, each frame
// with the rig's noise and through its pipelines; in every view the taught
// model (made at angle 0) is searched over the full circle. Recognised: the
// best match lies within 2 px and 1 deg of the truth.
#include <functional>
#include <string>
#include <vector>

#include "world.h"

namespace multiscope::experiments {

struct RecognitionOptions {
  int random_angles = 20;
  int sweep_step_deg = 1;  // 0..359 in these steps; 0 = no sweep
  double position_tol_px = 2;
  double angle_tol_deg = 1;
  double min_score = 30;       // what the search still reports as a match
  double max_offset_um = 150;  // the random poses also shift the part by up to this
  std::function<void(int done, int total)> progress;
};

struct RecognitionTrial {
  double angle_deg = 0;                                    // the part's world angle
  bool random = false;                                     // one of the random poses (else the sweep)
  std::vector<bool> recognised;                            // per view
  std::vector<double> score;                               // per view, of the best match (0: none)
  std::vector<double> position_error_px, angle_error_deg;  // per view (NaN: no match)
};

struct RecognitionView {
  std::string name;
  double zoom = 0;
  int trials = 0, recognised = 0;
  double rate_pct = 0;
  double worst_angle_deg = 0;  // the part angle of the largest angle error (or of a miss)
  double max_position_error_px = 0, max_angle_error_deg = 0;  // over recognised trials
  double min_score = 100;                                     // over recognised trials
  double mean_search_ms = 0;
};

struct RecognitionResult {
  std::string rig;
  int angles = 0;
  std::vector<RecognitionView> views;
  std::vector<RecognitionTrial> trials;
};

RecognitionResult run_recognition(const ExperimentRig& rig, const RecognitionOptions& options = {});

}  // namespace multiscope::experiments
