#pragma once
// One target through the frames of one camera, in that camera's pixels: the
// single-view counterpart of MultiViewTracker, for footage that has no rig
// (a file sequence, a video, one camera of a recording).
//
// Each frame the model's centre and angle are predicted (alpha-beta, per
// second of the frames' timestamps) and the model is searched only in a
// window around the prediction and an angle window around the predicted
// angle; the angle is followed without limit (unwrapped: a part may turn any
// number of times), within `angles` when the target's rotation is bounded.
// When the window finds nothing above the minimum score the whole frame is
// searched over the whole angle range at once (re-acquisition); a frame where
// that fails too is lost, and the prediction coasts until the target is found
// again. Positions follow match::find_matches: the model's centre, pixel
// centres at integers; angles counter-clockwise on screen from the model.
#include <optional>

#include "multiscope/match/ncc_search.h"
#include "multiscope/track/alpha_beta.h"

namespace multiscope::track {

struct SequenceTrackerOptions {
  match::AngleRange angles{-180, 180};  // the turns the target may take from its model (full: unlimited)
  double min_score = 50;                // percent (eq. 3.5)
  double window_px = 12;                // search radius around the prediction, plus half a frame's motion
  double angle_window_deg = 8;          // search +- this around the predicted angle
};

struct SequencePose {
  double x_px = 0, y_px = 0, angle_deg = 0;
};

struct SequenceStep {
  bool found = false;
  bool reacquired = false;  // found by the whole-frame search, not in the window
  double x_px = 0, y_px = 0;
  double angle_deg = 0;  // in (-180, 180]
  double score = 0;      // 0 when not found
  int lost_frames = 0;   // frames in a row without the target, this one included
};

class SequenceTracker {
 public:
  // The model must have been made for `options.angles` or a wider range.
  // `start`: where the model lies in the first frame (a box the user drew);
  // without it the first frame is searched whole. InputError for options
  // out of range or a model that does not cover the angles.
  SequenceTracker(match::NccModel model, SequenceTrackerOptions options = {},
                  std::optional<SequencePose> start = std::nullopt);
  // The frame is 8-bit grey, taken at t_s (seconds; any origin, increasing).
  SequenceStep update(const cv::Mat& frame, double t_s);
  const match::NccModel& model() const { return model_; }

 private:
  std::optional<match::Match> search_window(const cv::Mat& frame, double dt);
  std::optional<match::Match> search_all(const cv::Mat& frame) const;
  match::AngleRange angle_window(double predicted_deg) const;

  match::NccModel model_;
  SequenceTrackerOptions opt_;
  AlphaBeta x_, y_, a_;  // a_: unwrapped degrees
  bool tracking_ = false;
  bool started_ = false;
  double last_t_ = 0;
  int lost_ = 0;
};

}  // namespace multiscope::track
