#include "multiscope/stage/manipulator.h"

#include <cmath>
#include <sstream>

namespace multiscope::stage {

std::string jaw_refusal_reason(const JawLimits& l, const JawRequest& r) {
  std::ostringstream why;
  if (!std::isfinite(r.width_um)) return "jaw width is not a number";
  if (r.width_um < l.min_width_um || r.width_um > l.max_width_um) {
    why << "jaw width " << r.width_um << " um is outside [" << l.min_width_um << ", " << l.max_width_um << "] um";
    return why.str();
  }
  if (!std::isfinite(r.speed_um_s) || r.speed_um_s < 0) return "jaw speed must be a non-negative number";
  if (r.speed_um_s > l.max_speed_um_s) {
    why << "jaw speed " << r.speed_um_s << " um/s is above the limit " << l.max_speed_um_s << " um/s";
    return why.str();
  }
  if (!(r.timeout_s > 0)) return "jaw timeout must be positive";
  return "";
}

std::string wrist_refusal_reason(const WristLimits& l, const WristRequest& r) {
  std::ostringstream why;
  if (!std::isfinite(r.angle_deg)) return "wrist angle is not a number";
  if (r.angle_deg < l.min_deg || r.angle_deg > l.max_deg) {
    why << "wrist angle " << r.angle_deg << " deg is outside [" << l.min_deg << ", " << l.max_deg << "] deg";
    return why.str();
  }
  if (!std::isfinite(r.speed_deg_s) || r.speed_deg_s < 0) return "wrist speed must be a non-negative number";
  if (r.speed_deg_s > l.max_speed_deg_s) {
    why << "wrist speed " << r.speed_deg_s << " deg/s is above the limit " << l.max_speed_deg_s << " deg/s";
    return why.str();
  }
  if (!(r.timeout_s > 0)) return "wrist timeout must be positive";
  return "";
}

}  // namespace multiscope::stage
