#pragma once
// Path estimation of the micro gripper (the paper's §4 step): the gripper is
// tracked as its two jaws, each a target of its own whose point is the inner
// corner of its tip, so that the jaws' opening is measured rather than
// assumed (one model of both jaws stops matching once they move). From the
// two jaws' fused world positions this gives the tip (their midpoint), the
// jaws' direction and the opening; the height comes from the manipulator's z
// and the offset focus found for it. Each quantity is filtered (alpha-beta)
// so the path is predicted between frames, and a frame where one jaw is lost
// still places the tip from the other and the last opening.
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/track/alpha_beta.h"
#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::track {

struct GripperPathOptions {
  double alpha = 0.85, beta = 0.5;  // the filters' gains (alpha_beta.h)
  size_t history = 3000;            // estimates kept as the executed path (100 s at 30 fps)
};

struct GripperEstimate {
  double t_s = 0;
  bool tracked = false;  // measured this frame (at least one jaw); false: predicted
  int jaws_seen = 0;
  cv::Point2d tip_um;    // world, the midpoint between the jaws' tips
  double angle_deg = 0;  // the jaws' direction, world, counter-clockwise on screen
  double opening_um = NAN;
  double z_um = NAN;  // the jaws' underside, world (NaN: no height given)
  cv::Point3d velocity_um_s;
  double opening_rate_um_s = 0;
};

class GripperPathEstimator {
 public:
  explicit GripperPathEstimator(GripperPathOptions options = {});
  // One frame: the tracker's states of the jaw on the gripper's +y side and
  // of the one on its -y side (their points: the tips' inner corners), and the
  // jaws' height (NaN when unknown). InputError when time runs backwards.
  GripperEstimate update(double t_s, const TargetState& plus_jaw, const TargetState& minus_jaw, double z_um = NAN);
  // Where the filters put the gripper at t_s (between or after frames).
  GripperEstimate predict(double t_s) const;
  // The estimates so far, oldest first (the executed path).
  const std::vector<GripperEstimate>& path() const { return path_; }
  bool started() const { return started_; }

 private:
  void fold(double t_s, cv::Point2d tip, double angle_deg, double opening_um, double z_um);

  GripperPathOptions opt_;
  AlphaBeta x_, y_, z_, angle_, opening_;
  bool started_ = false;
  double last_t_ = 0;
  std::vector<GripperEstimate> path_;
};

// The jaws' closing direction (the gripper's +y axis) in the world for a jaw angle.
cv::Point2d jaw_normal(double angle_deg);

}  // namespace multiscope::track
