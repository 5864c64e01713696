#pragma once
// The stage interface: asynchronous absolute and relative moves in um that
// complete or fail (a future), velocity, stop, home, position, limits.
// A move that is refused, times out or is stopped says so with a reason; it
// is never reported done while the stage still moves.
#include <functional>
#include <future>
#include <string>

#include "multiscope/stage/stage_travel.h"

namespace multiscope::stage {

struct StagePosition {
  double x_um = 0, y_um = 0, z_um = 0;
};
// Where the stage is now, as whoever knows tells it (a stage, its telemetry).
using StagePositionFn = std::function<StagePosition()>;

enum class MoveStatus { done, refused, timed_out, stopped };
std::string to_string(MoveStatus s);

struct MoveResult {
  MoveStatus status = MoveStatus::done;
  std::string reason;      // why it was refused, timed out or stopped
  StagePosition position;  // where the stage was when the move ended
  double duration_s = 0;   // from command to settled (stage clock)
};

struct MoveRequest {
  StagePosition target;
  double speed_um_s = 0;  // 0 = the stage's current velocity setting
  double timeout_s = 30;  // stage clock; the stage stops when it passes
};

class Stage {
 public:
  virtual ~Stage() = default;
  virtual std::future<MoveResult> move_to(const MoveRequest& request) = 0;
  std::future<MoveResult> move_by(double dx_um, double dy_um, double dz_um = 0, double speed_um_s = 0);
  // Stops any move (its future reports `stopped`).
  virtual void stop(const std::string& why) = 0;
  virtual std::future<MoveResult> home() = 0;
  virtual void set_velocity(double um_s) = 0;  // refused (InputError) above the limit
  virtual double velocity() const = 0;
  virtual StagePosition position() const = 0;
  virtual bool moving() const = 0;
  virtual const StageTravel& limits() const = 0;
};

// Why a request would be refused ("" when it is acceptable): a target outside
// travel or a speed above the limit, naming the axis and the values.
std::string refusal_reason(const StageTravel& limits, const MoveRequest& r);
// InputError unless 0 < um_s <= the travel's maximum speed (set_velocity).
void check_velocity(const StageTravel& limits, double um_s);

}  // namespace multiscope::stage
