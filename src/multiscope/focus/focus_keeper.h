#pragma once
// Keeps a tracked target in focus while it moves (a part lifted or carried,
// a plate that is not flat). The stage's z is dithered about the focus
// estimate, a sine of a few um (well inside the depth of field), and every
// frame counts: near focus the curve is a Gaussian in z of known width w,
//   ln s = a - (z - c)^2 / (2 w^2),
// so over the last frames ln s + u^2 / (2 w^2) is a straight line in u whose
// slope is c / w^2, u being each frame's z less the drift since (the rate
// the keeper has estimated). The fit's centre, brought to now, corrects an
// alpha-beta estimate of the focus and its rate, so a target moving steadily
// in z is followed without a lag. Frames are used at the z they were taken
// at, wherever the stage's dynamics left it.
//
// FocusKeeper is the per-frame step (for a node's frame loop);
// keep_in_focus() runs it with the tracker for a number of frames, moving
// the target's region with the tracked pose.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "multiscope/focus/focus_io.h"
#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::focus {

struct KeepFocusOptions {
  Measure measure = Measure::tenengrad;
  int view = -1;          // the view whose sharpness is kept (-1: the last, the highest zoom)
  double dither_um = 20;  // amplitude of the sine about the estimate (0.16 px of blur at 250 um depth of field)
  int dither_period_frames = 8;
  int window_frames = 8;    // frames in each fit
  double width_um = 100;    // the focus curve's Gaussian sigma in that view (AutofocusResult gives one)
  double gain = 0.5;        // share of a fit's difference taken into the estimate
  double rate_gain = 0.3;   // ... and into its rate
  double max_step_um = 40;  // largest correction per frame
  double frame_interval_s = 1.0 / 30;
  double keep = 0.8;  // share of the target's size measured (target_regions)
};

class FocusKeeper {
 public:
  // InputError for non-positive dither, width, gains, step or interval, or a
  // period or window under 3 frames.
  FocusKeeper(double focus_z_um, const KeepFocusOptions& options = {});
  // A frame taken at t_s with the stage at z_um scored `sharpness` (> 0; a
  // frame without is skipped) in the kept view; returns the z to command
  // for the next frame.
  double update(double t_s, double z_um, double sharpness);
  double focus_z_um() const { return focus_z_um_; }
  double rate_um_s() const { return rate_um_s_; }

 private:
  struct Sample {
    double t_s, z_um, log_s;
  };
  std::optional<double> fit_centre(double t_now) const;

  KeepFocusOptions o_;
  double focus_z_um_, rate_um_s_ = 0;
  std::optional<double> last_t_;
  std::vector<Sample> window_;
  long frame_ = 0;
};

struct KeptFrame {
  double t_s = 0;
  double z_um = 0;         // where the frame was taken
  double focus_z_um = 0;   // the keeper's estimate after it
  double sharpness = NAN;  // in the kept view (NaN: the target was not seen there)
  bool tracked = false;
};

struct KeepFocusResult {
  int frames = 0;
  std::vector<KeptFrame> list;
  std::string reason;  // non-empty when it stopped early (the target lost)
};

// Runs the keeper for `frames` frames on target `target` of the tracker
// (already added), from the stage's z now. `on_frame` (optional) sees every
// frame. The stage moves asynchronously, a new command superseding the last.
KeepFocusResult keep_in_focus(FocusIO& io, track::MultiViewTracker& tracker, int target, int frames,
                              const KeepFocusOptions& options = {},
                              const std::function<void(const KeptFrame&)>& on_frame = {});

}  // namespace multiscope::focus
