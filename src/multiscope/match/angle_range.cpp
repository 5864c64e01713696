#include "multiscope/match/angle_range.h"

#include <cmath>
#include <cstdlib>

#include "multiscope/common/error.h"

namespace multiscope::match {

namespace {
bool parse_number(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(out);
}
}  // namespace

double wrap_deg(double a) {
  a = std::fmod(a, 360.0);
  if (a <= -180.0) a += 360.0;
  if (a > 180.0) a -= 360.0;
  return a;
}

void validate(const AngleRange& r, const std::string& what) {
  if (!std::isfinite(r.min_deg) || !std::isfinite(r.max_deg))
    throw InputError(what + ": angles must be finite numbers");
  if (r.min_deg > r.max_deg) throw InputError(what + ": minimum angle is larger than the maximum");
  if (r.max_deg - r.min_deg > 360.0 + 1e-9) throw InputError(what + ": angle span exceeds 360 degrees");
}

AngleRange parse_angle_range(const std::string& text, const std::string& what) {
  AngleRange r;
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    if (!parse_number(text, r.min_deg)) throw InputError(what + ": expected MIN:MAX in degrees, got '" + text + "'");
    r.max_deg = r.min_deg;
  } else if (!parse_number(text.substr(0, colon), r.min_deg) || !parse_number(text.substr(colon + 1), r.max_deg)) {
    throw InputError(what + ": expected MIN:MAX in degrees, got '" + text + "'");
  }
  validate(r, what);
  return r;
}

bool AngleRange::covers(const AngleRange& inner) const {
  if (full_circle()) return true;
  const double tol = 1e-9;
  // Compare after shifting inner by whole turns to the nearest placement.
  for (double k : {-360.0, 0.0, 360.0})
    if (inner.min_deg + k >= min_deg - tol && inner.max_deg + k <= max_deg + tol) return true;
  return false;
}

}  // namespace multiscope::match
