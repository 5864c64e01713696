#include "multiscope/match/scale_range.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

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

void validate(const ScaleRange& r, const std::string& what) {
  if (!std::isfinite(r.min) || !std::isfinite(r.max)) throw InputError(what + ": scales must be finite numbers");
  if (r.min > r.max) throw InputError(what + ": minimum scale " + to_string(r) + " is larger than the maximum");
  if (r.min < kMinScale - 1e-12 || r.max > kMaxScale + 1e-12)
    throw InputError(what + ": scales must lie within 0.5..2, got " + to_string(r));
}

ScaleRange parse_scale_range(const std::string& text, const std::string& what) {
  ScaleRange r;
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    if (!parse_number(text, r.min)) throw InputError(what + ": expected MIN:MAX (e.g. 0.9:1.1), got '" + text + "'");
    r.max = r.min;
  } else if (!parse_number(text.substr(0, colon), r.min) || !parse_number(text.substr(colon + 1), r.max)) {
    throw InputError(what + ": expected MIN:MAX (e.g. 0.9:1.1), got '" + text + "'");
  }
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
