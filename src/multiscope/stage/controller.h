#pragma once
// What a device stage needs from one controller protocol (PI GCS, Zaber
// ASCII): the on-connect queries, a move, the motion status, stop, home and
// velocity, in stage micrometres. DeviceStage (device_stage.h) builds the
// Stage interface on it: futures, supersession, timeouts, travel checks.
// Every method is one or more exchanges in one session of the port, so a
// protocol sequence (a command and the error check after it) is never split
// by another thread's.
#include <array>
#include <string>
#include <vector>

#include "multiscope/common/error.h"
#include "multiscope/stage/stage.h"

namespace multiscope::stage {

// A reply that does not parse as the protocol says it must.
class GarbledReply : public RuntimeFailure {
 public:
  explicit GarbledReply(const std::string& what) : RuntimeFailure(what) {}
};

// The controller answered and refused (a PI error code, a Zaber RJ): the
// message gives the code and its meaning.
class ControllerRefusal : public RuntimeFailure {
 public:
  explicit ControllerRefusal(const std::string& what) : RuntimeFailure(what) {}
};

struct ControllerInfo {
  std::string driver;               // "pi-gcs", "zaber"
  std::string id;                   // *IDN?, the Zaber device ids
  std::array<std::string, 3> axes;  // the controller axis of x, y, z ("" = none)
  StageTravel travel;               // the controller's own, in stage um (unmapped axes [0, 0])
  double velocity_um_s = 0;         // its current setting
};

struct MotionStatus {
  StagePosition position;
  bool moving = false;   // an axis is in motion
  bool settled = false;  // every mapped axis is at rest on its target
  std::string fault;     // a fault that ends a move (a Zaber F flag), "" = none
  std::string warning;   // warnings and notices worth reporting, "" = none
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual ControllerInfo connect() = 0;
  // Why a move of these axes cannot start ("" = it can): an axis that is not
  // referenced or has its servo off, so the user is told to run home.
  virtual std::string move_refusal(const std::array<bool, 3>& axes) = 0;
  // Starts a move of the flagged axes to `target` at `speed_um_s`;
  // ControllerRefusal when the controller refuses it.
  virtual void move(const StagePosition& target, const std::array<bool, 3>& axes, double speed_um_s) = 0;
  // Position and motion; `settled` considers the flagged axes (none: only
  // the position and whether anything moves are asked).
  virtual MotionStatus status(const std::array<bool, 3>& axes) = 0;
  // After a move settled: the controller's error, "" = none (PI: ERR?).
  virtual std::string error_after_move() = 0;
  // Stops every axis and clears the error the stop itself raises; returns
  // another error found while doing so ("" = none).
  virtual std::string halt() = 0;
  // Starts referencing every mapped axis (servo on first where there is one).
  virtual void start_home() = 0;
  // After homing settled: why the axes are not referenced ("" = they are).
  virtual std::string home_result() = 0;
  virtual StagePosition position() = 0;
  // What a move's command looks like, for messages ("MOV 1 0.1 2 0.2").
  virtual std::string describe_move(const StagePosition& target, const std::array<bool, 3>& axes) const = 0;
};

}  // namespace multiscope::stage
