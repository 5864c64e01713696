#include "multiscope/match/angle_range.h"

#include <cmath>
#include <cstdlib>

#include "multiscope/common/error.h"
#include "multiscope/match/range_text.h"

namespace multiscope::match {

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
  if (!parse_range_text(text, r.min_deg, r.max_deg))
    throw InputError(what + ": expected MIN:MAX in degrees, got '" + text + "'");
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
