#pragma once
// How a focus search meets the world, as control::ServoIO does for the
// servo: the rig's cameras, the stage, and time passing. A search moves the
// stage's z, waits until it has settled and one frame has been exposed,
// captures every view and scores the target's region in each.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "multiscope/camera/camera_set.h"
#include "multiscope/focus/measures.h"
#include "multiscope/stage/stage.h"

namespace multiscope::focus {

struct FocusIO {
  // The cameras: a set read here, or (where another thread owns the set, as
  // in the vision node) a capture function and the cameras' names.
  camera::CameraSet* cameras = nullptr;
  std::function<camera::CameraCapture()> capture;
  std::vector<std::string> names;
  stage::Stage* stage = nullptr;
  std::function<void(double dt_s)> wait;  // simulated: advance the stage's clock; real: sleep
};

struct ZMoveOptions {
  double speed_um_s = 1000;            // capped at the stage's limit
  double poll_s = 0.002;               // how often the move is asked whether it has ended
  double frame_interval_s = 1.0 / 30;  // after the stage settles, one frame is exposed before the capture
  double timeout_s = 10;               // per move
};

// InputError unless the cameras (a set, or a capture with names), stage and wait are all set.
void check(const FocusIO& io);

// One capture of every camera, its number and names: the set's, or the capture function's.
camera::CameraCapture capture(FocusIO& io);
int camera_count(const FocusIO& io);
std::string camera_name(const FocusIO& io, int camera);

// z clamped to the stage's travel.
double clamp_to_travel(const stage::Stage& stage, double z_um);

// Moves the stage's z (x and y kept) and waits until it has settled, plus one
// frame interval. Returns the time waited (seconds, on io.wait's clock).
// RuntimeFailure when the stage refuses, stops or times out the move.
double move_z_and_settle(FocusIO& io, double z_um, const ZMoveOptions& options);

// The sharpness of each view's raw frame in its region (NaN for a view
// without one): focus is measured on the raw frames, since the cameras'
// pipelines (an opening, a notch) remove the fine detail a measure sees.
std::vector<double> score_views(const camera::CameraCapture& capture, const std::vector<std::optional<Region>>& regions,
                                Measure measure);

// The z a capture was taken at: its frames' own record where the source
// knows it (the simulator), else the stage's position now.
double capture_z_um(const camera::CameraCapture& capture, const stage::Stage& stage);

}  // namespace multiscope::focus
