#pragma once
// An interval of scales (model size in the image / model size taught), for a
// zoom knob that was turned or a lens whose focus breathes. 1:1 = no scale
// search.
#include <string>

namespace multiscope::match {

struct ScaleRange {
  double min = 1.0;
  double max = 1.0;

  bool is_one() const { return min == 1.0 && max == 1.0; }
  bool single() const { return min == max; }
  // True when every scale of `inner` is a scale of this range.
  bool covers(const ScaleRange& inner) const;
};

// The widest range accepted: a factor of two either way.
constexpr double kMinScale = 0.5, kMaxScale = 2.0;

// Parses "MIN:MAX" (or a single "S" for S:S); throws InputError naming `what`
// on bad text, MIN > MAX, or a scale outside 0.5..2.
ScaleRange parse_scale_range(const std::string& text, const std::string& what = "scales");
void validate(const ScaleRange& r, const std::string& what = "scales");
std::string to_string(const ScaleRange& r);

}  // namespace multiscope::match
