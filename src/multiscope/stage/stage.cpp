#include "multiscope/stage/stage.h"

#include <cmath>
#include <sstream>

#include "multiscope/common/error.h"

namespace multiscope::stage {

std::string to_string(MoveStatus s) {
  switch (s) {
    case MoveStatus::done:
      return "done";
    case MoveStatus::refused:
      return "refused";
    case MoveStatus::timed_out:
      return "timed_out";
    case MoveStatus::stopped:
      return "stopped";
  }
  return "unknown";
}

std::future<MoveResult> Stage::move_by(double dx_um, double dy_um, double dz_um, double speed_um_s) {
  const StagePosition p = position();
  MoveRequest r;
  r.target = {p.x_um + dx_um, p.y_um + dy_um, p.z_um + dz_um};
  r.speed_um_s = speed_um_s;
  return move_to(r);
}

void check_velocity(const StageTravel& limits, double um_s) {
  if (!(um_s > 0) || um_s > limits.max_speed_um_s)
    throw InputError("stage velocity: " + std::to_string(um_s) + " um/s is outside (0, " +
                     std::to_string(limits.max_speed_um_s) + "]");
}

std::string refusal_reason(const StageTravel& t, const MoveRequest& r) {
  std::ostringstream why;
  auto axis = [&](const char* name, double v, double lo, double hi) {
    if (!std::isfinite(v)) {
      why << name << " target is not a number";
      return false;
    }
    if (v < lo || v > hi) {
      why << name << " target " << v << " um is outside the travel [" << lo << ", " << hi << "] um";
      return false;
    }
    return true;
  };
  if (!axis("x", r.target.x_um, t.x_min_um, t.x_max_um) || !axis("y", r.target.y_um, t.y_min_um, t.y_max_um) ||
      !axis("z", r.target.z_um, t.z_min_um, t.z_max_um))
    return why.str();
  if (!std::isfinite(r.speed_um_s) || r.speed_um_s < 0) return "speed must be a non-negative number";
  if (r.speed_um_s > t.max_speed_um_s) {
    why << "speed " << r.speed_um_s << " um/s is above the limit " << t.max_speed_um_s << " um/s";
    return why.str();
  }
  if (!(r.timeout_s > 0)) return "timeout must be positive";
  return "";
}

}  // namespace multiscope::stage
