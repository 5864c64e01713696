#pragma once
// The gripper's manipulator: an XYZ positioner that speaks the stage's
// interface (moves are futures, done only once settled, refused outside
// travel or above the speed limit, stopped by stop()), plus a wrist that
// turns the jaws about the vertical (to align them with a part and to set
// the angle it is placed at) and the jaws, opened or closed to a width. Closing on a part ends where the jaws meet it:
// the result says so (`blocked`) and gives the width they stopped at, which is how a grip is told from a miss.
#include <future>
#include <string>

#include "multiscope/stage/stage.h"

namespace multiscope::stage {

struct JawLimits {
  double min_width_um = 0;     // fully closed
  double max_width_um = 1000;  // fully open: past the 600 um IC's width with room to spare
  double max_speed_um_s = 500;
};

struct JawRequest {
  double width_um = 0;
  double speed_um_s = 0;  // 0 = the limit
  double timeout_s = 10;
};

struct JawResult {
  MoveStatus status = MoveStatus::done;
  std::string reason;     // why it was refused, timed out or stopped
  double width_um = 0;    // the opening when it ended
  bool blocked = false;   // closing stopped on something between the jaws
  double duration_s = 0;  // from command to still (the manipulator's clock)
};

// The wrist's angle is the jaws' direction in the world, degrees counter-clockwise on screen.
struct WristLimits {
  double min_deg = -200, max_deg = 200;  // a little past a half turn each way
  double max_speed_deg_s = 90;
};

struct WristRequest {
  double angle_deg = 0;
  double speed_deg_s = 0;  // 0 = the limit
  double timeout_s = 10;
};

struct WristResult {
  MoveStatus status = MoveStatus::done;
  std::string reason;
  double angle_deg = 0;  // where the wrist was when the turn ended
  double duration_s = 0;
};

class Manipulator : public Stage {
 public:
  // Opens or closes the jaws to a width. A new jaw command supersedes the last
  // (its future: stopped); stop() stops the jaws too.
  virtual std::future<JawResult> set_jaws(const JawRequest& request) = 0;
  virtual double jaw_width_um() const = 0;
  virtual bool jaws_moving() const = 0;
  virtual const JawLimits& jaw_limits() const = 0;
  // Turns the wrist; a new turn supersedes the last, stop() stops it too.
  virtual std::future<WristResult> turn_wrist(const WristRequest& request) = 0;
  virtual double wrist_angle_deg() const = 0;
  virtual bool wrist_moving() const = 0;
  virtual const WristLimits& wrist_limits() const = 0;
};

// Why a jaw command would be refused ("" when it is acceptable): a width outside
// [min, max], a speed above the limit, a timeout that is not positive.
std::string jaw_refusal_reason(const JawLimits& limits, const JawRequest& r);
// The same for a wrist turn: an angle outside [min, max], a speed above the limit, a bad timeout.
std::string wrist_refusal_reason(const WristLimits& limits, const WristRequest& r);

}  // namespace multiscope::stage
