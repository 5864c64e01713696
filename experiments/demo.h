#pragma once
// The main job on the built-in simulator, as an operator would run it: two
// ICs and the gripper under the microscope; the part "IC" chosen from the
// catalogue is found in the low zoom and centred in the high zoom
// (selective field of view), and its top brought into the high zoom's focus
// (autofocus on the stage's z, docs/focus.md); then the stage sweeps the plate to and fro
// while every target is tracked in every view (the part leaves the high zoom
// and is handed back to it), and per frame the paper's Algorithm #4 output
// is produced: positions, angles, sizes, scores, views, distances.
#include <functional>
#include <string>
#include <vector>

#include "multiscope/focus/autofocus.h"
#include "servo_runs.h"
#include "world.h"

namespace multiscope::experiments {

struct DemoOptions {
  cv::Point3d target{-450, 900, 35};    // plate pose of the part to centre (um, deg)
  cv::Point3d other{-650, -350, -20};   // a second IC of the same kind
  cv::Point3d gripper{-1000, 1250, 0};  // world pose of the gripper's tips
  double sweep_amplitude_um = 1500;     // enough to carry the part out of the high zoom and back
  double sweep_period_s = 10;           // peak speed 2 pi A / T = 942 um/s, under the 1 mm/s limit
  int sweep_cycles = 3;
  double frame_rate_hz = 30;
  control::ServoOptions servo;
  bool focus = true;  // autofocus on the part's top after centring it
  focus::AutofocusOptions autofocus;
  // The part's models (e.g. from the parts database); taught from a render
  // of the part alone when not given. The demo's ICs are demo_part_spec().
  std::optional<track::TargetModel> part_model;
  // Called once per frame of the tracking run, and with the views at chosen moments.
  std::function<void(const track::TrackFrame&, const sim::FrameTruth&)> on_frame;
  // Called with every capture of both runs (raw frames with their stage
  // positions, and filtered), before it is tracked: a recorder's feed.
  std::function<void(const camera::CameraCapture&)> on_capture;
  std::function<void(const std::string& moment, const std::vector<cv::Mat>& views, const track::TrackFrame&)>
      on_snapshot;
};

struct DemoTargetSummary {
  std::string name;
  int frames = 0, tracked_frames = 0;
  double max_error_um = 0;       // fused estimate against the truth, over tracked frames
  std::vector<int> view_frames;  // per view: frames measured there
  int handoffs = 0;              // times it came back into the high zoom
};

// Autofocus on the centred part, and its match score in the high zoom on a
// frame before and after (the tracker's, 0-100).
struct DemoFocus {
  bool run = false;  // tried (the option is on and the part was centred)
  bool succeeded = false;
  std::string reason;
  double start_z_um = 0, z_um = 0;
  double error_um = 0;  // against the truth: where the part's top is in the high zoom's focus
  int frames = 0;
  double time_s = 0;  // stage clock
  double high_score_before = 0, high_score_after = 0;
};

struct DemoResult {
  ServoRun servo;  // selective field of view on "IC"
  DemoFocus focus;
  int frames = 0;  // of the tracking run
  double sim_time_s = 0;
  std::vector<DemoTargetSummary> targets;
  double max_distance_error_um = 0;  // IC to IC, against the truth
  double mean_frame_ms = 0;          // capture + filters + tracking, wall clock per frame triple
};

DemoResult run_demo(const ExperimentRig& rig, const DemoOptions& options = {});

// The IC the demo places (twice): what its model must have been taught on.
sim::PartSpec demo_part_spec();

// Draws the tracker's targets (rotated box, name, score) on a copy of each
// view, the high zoom's field outlined in the others.
std::vector<cv::Mat> annotate_views(const std::vector<cv::Mat>& views,
                                    const std::vector<geometry::ViewGeometry>& geometry, const track::TrackFrame& frame,
                                    const std::vector<track::TargetModel>& models);

}  // namespace multiscope::experiments
