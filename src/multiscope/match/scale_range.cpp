#include "multiscope/match/scale_range.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "multiscope/common/error.h"
#include "multiscope/match/range_text.h"

namespace multiscope::match {

void validate(const ScaleRange& r, const std::string& what) {
  if (!std::isfinite(r.min) || !std::isfinite(r.max)) throw InputError(what + ": scales must be finite numbers");
  if (r.min > r.max) throw InputError(what + ": minimum scale " + to_string(r) + " is larger than the maximum");
  if (r.min < kMinScale - 1e-12 || r.max > kMaxScale + 1e-12)
    throw InputError(what + ": scales must lie within 0.5..2, got " + to_string(r));
}

ScaleRange parse_scale_range(const std::string& text, const std::string& what) {
  ScaleRange r;
  if (!parse_range_text(text, r.min, r.max))
    throw InputError(what + ": expected MIN:MAX (e.g. 0.9:1.1), got '" + text + "'");
  validate(r, what);
  return r;
}

bool ScaleRange::covers(const ScaleRange& inner) const {
  const double tol = 1e-9;
  return inner.min >= min - tol && inner.max <= max + tol;
}

std::string to_string(const ScaleRange& r) {
  std::ostringstream s;
  s << r.min << ":" << r.max;
  return s.str();
}

}  // namespace multiscope::match
