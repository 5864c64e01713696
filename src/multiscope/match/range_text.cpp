#include "multiscope/match/range_text.h"

#include <cmath>
#include <cstdlib>

namespace multiscope::match {

namespace {
bool parse_number(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(out);
}
}  // namespace

bool parse_range_text(const std::string& text, double& min, double& max) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    if (!parse_number(text, min)) return false;
    max = min;
    return true;
  }
  return parse_number(text.substr(0, colon), min) && parse_number(text.substr(colon + 1), max);
}

}  // namespace multiscope::match
