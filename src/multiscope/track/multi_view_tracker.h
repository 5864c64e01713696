#pragma once
// Tracks several targets (parts, the gripper) in every view of a rig, frame
// after frame. Each target is predicted in world micrometres (alpha-beta);
// each view that should see it is searched only in a window around the
// prediction and a small angle range around the last angle; the views'
// estimates are fused, weighted by their precision (higher zoom weighs more),
// after dropping any view that disagrees beyond a gate (a false match). A lost
// target is re-acquired from the lowest zoom, and a target entering a higher
// zoom is picked up there through the rig geometry (hand-off).
#include <optional>
#include <string>
#include <vector>

#include "multiscope/geometry/view_geometry.h"
#include "multiscope/match/ncc_model.h"
#include "multiscope/track/alpha_beta.h"

namespace multiscope::track {

// What to look for: one model per view (empty = not searched in that view),
// each made at that view's magnification with the full angle range.
struct TargetModel {
  std::string name;
  std::vector<std::optional<match::NccModel>> per_view;
  // Per view: the object's centre relative to the model's centre, in model
  // pixels (a model cut on the pixel grid is rarely centred on the object).
  std::vector<cv::Point2d> center_offset_px;
  double angle0_deg = 0;  // the object's world angle when the models were made
  cv::Size2d size_um;     // physical size (length x width)
  // This target's minimum score, in place of the tracker's (TrackerOptions::min_score).
  std::optional<double> min_score;
};

// The object's centre in view `view`'s pixels for a match of that view's
// model (the model's centre plus its offset, turned with the match).
cv::Point2d object_center_px(const TargetModel& model, int view, cv::Point2d match_px, double match_angle_deg);

struct TrackerOptions {
  double min_score = 75;        // percent, per view (similar parts score 60-70)
  double window_px = 12;        // search radius around the prediction (plus motion)
  double angle_window_deg = 8;  // search +- this around the predicted angle
  double scale_window = 0.02;   // models with a scale range: search +- this share around the last scale
  double precision_px = 0.05;   // one view's position precision, px (its weight)
  double gate_um = 25;          // views further than this from the fused estimate are dropped
  int lost_after_frames = 2;    // frames without any view before re-acquisition
  double edge_margin_px = 2;    // a view searches a target only when its model fits this far inside
};

struct ViewObservation {
  bool expected = false;  // the prediction lies in this view
  bool found = false;     // a match above the minimum score
  bool used = false;      // taken into the fused estimate
  cv::Point2d px;         // matched position
  double angle_deg = 0;   // in the view
  double scale = 1.0;     // the model's scale in the view (1 without a scale range)
  double score = 0;
};

struct TargetState {
  std::string name;
  bool tracked = false;  // measured this frame
  int lost_frames = 0;
  cv::Point2d um;  // fused world position
  cv::Point2d velocity_um_s;
  double angle_deg = 0;  // world angle
  double scale = 1.0;    // of the target's models, fused over the views (1 without scale ranges)
  cv::Size2d size_um;
  std::vector<ViewObservation> views;
  std::vector<cv::Point2d> px;  // the fused position in each view's pixels
};

struct TargetDistance {
  std::string a, b;
  double um = 0;
  std::vector<double> px;  // in each view, from the views' own matches when both are found there
};

struct TrackFrame {
  double t_s = 0;
  std::vector<TargetState> targets;
  std::vector<TargetDistance> distances;
};

class MultiViewTracker {
 public:
  MultiViewTracker(std::vector<geometry::ViewGeometry> views, TrackerOptions options = {});
  // Adds a target; with an initial world pose it starts tracked, otherwise it
  // is acquired from the lowest-zoom view on the next update.
  int add_target(TargetModel model, std::optional<cv::Point2d> initial_um = std::nullopt, double initial_angle_deg = 0);
  // Adds a target to acquire only within radius_um of near_um, at any angle:
  // the operator pointed at one of several identical parts.
  int add_target_near(TargetModel model, cv::Point2d near_um, double radius_um);
  // While `target` is lost, takes it back only within radius_um of near_um
  // (at any angle, or within the angle window of angle_deg): what else is
  // known says where it must be (the other jaw of a gripper, the arm's
  // moves). The hint lasts until the target is acquired again.
  void hint(int target, cv::Point2d near_um, double radius_um, std::optional<double> angle_deg = std::nullopt);
  // The hint of an object that will not move (a gripper's jaw while the arm
  // is still): where the target is now and at its angle. Nothing for a
  // target not acquired yet.
  void hint_where_it_is(int target, double radius_um);
  // Forgets where `target` is (what else is known says the tracker follows
  // the wrong thing) and acquires it again from the next frame, only as hint()
  // says.
  void reacquire(int target, cv::Point2d near_um, double radius_um, std::optional<double> angle_deg = std::nullopt);
  // Searches `target` with other models from the next frame on, where it is
  // now (its pose, motion and state are kept): the object looks different
  // (a gripper's jaws blur as they leave the focal plane). Its name stays.
  void replace_model(int target, TargetModel model);
  // One frame per view, taken at time t_s. An empty frame (its camera is
  // down) is not searched: the target is measured in the other views, and
  // acquired from the lowest zoom that has a frame.
  TrackFrame update(const std::vector<cv::Mat>& frames, double t_s);
  const std::vector<geometry::ViewGeometry>& views() const { return views_; }
  // Tells the tracker the world moved by d_um since the last frame (a stage
  // move it commanded), so that predictions follow at once.
  void shift_world(cv::Point2d d_um);

 private:
  struct Track {
    TargetModel model;
    AlphaBeta x, y, a;
    bool acquired = false;
    std::optional<cv::Point2d> near_um;  // acquire only around here (until first acquired)
    double near_radius_um = 0;
    std::optional<double> near_angle_deg;  // and at about this world angle
    int lost = 0;
    double last_t = 0;
    double scale = 1.0;  // the last measured scale
    TargetState state;
  };
  // One view's measurement of a target: its world position, angle and scale,
  // weighted by the view's precision.
  struct ViewEstimate {
    size_t view;
    cv::Point2d um;
    double angle_deg, scale, weight;
  };
  // Where the target is predicted this frame.
  struct Prediction {
    cv::Point2d um;
    double angle_deg, speed_um_s, dt;
  };
  void check_model(TargetModel& model) const;  // InputError naming what is wrong; fills empty offsets
  bool acquire(Track& t, const std::vector<cv::Mat>& frames, double t_s);
  void measure(Track& t, const std::vector<cv::Mat>& frames, double dt, double t_s);
  // Searches view v around the prediction; fills the view's observation.
  std::optional<ViewEstimate> measure_view(Track& t, size_t v, const cv::Mat& frame, const Prediction& p) const;
  // The estimates of the views that agree, into the target's filters and state.
  void fuse(Track& t, const std::vector<ViewEstimate>& est, const Prediction& p) const;
  // The lowest zoom with a model and a frame; -1 when none.
  int lowest_zoom_view(const Track& t, const std::vector<cv::Mat>& frames) const;

  std::vector<geometry::ViewGeometry> views_;
  TrackerOptions opt_;
  std::vector<Track> tracks_;
};

}  // namespace multiscope::track
