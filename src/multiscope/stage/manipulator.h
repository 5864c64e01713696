#pragma once
// The gripper's manipulator: an XYZ positioner that speaks the stage's
// interface (moves are futures, done only once settled, refused outside
// travel or above the speed limit, stopped by stop()), plus the jaws, opened
// or closed to a width. Closing on a part ends where the jaws meet it: the
// result says so (`blocked`) and gives the width they stopped at, which is
// how a grip is told from a miss.
#include <future>
#include <string>

#include "multiscope/stage/stage.h"

namespace multiscope::stage {

struct JawLimits {
  double min_width_um = 0;    // fully closed
  double max_width_um = 600;  // fully open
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

class Manipulator : public Stage {
 public:
  // Opens or closes the jaws to a width. A new jaw command supersedes the last
  // (its future: stopped); stop() stops the jaws too.
  virtual std::future<JawResult> set_jaws(const JawRequest& request) = 0;
  virtual double jaw_width_um() const = 0;
  virtual bool jaws_moving() const = 0;
  virtual const JawLimits& jaw_limits() const = 0;
};

// Why a jaw command would be refused ("" when it is acceptable): a width outside
// [min, max], a speed above the limit, a timeout that is not positive.
std::string jaw_refusal_reason(const JawLimits& limits, const JawRequest& r);

}  // namespace multiscope::stage
