#pragma once
// An interval of angles in degrees (counter-clockwise on screen). A span of
// 360 degrees or more is the full circle, searched with wrap-around.
#include <string>

namespace multiscope::match {

struct AngleRange {
  double min_deg = 0.0;
  double max_deg = 0.0;

  bool full_circle() const { return max_deg - min_deg >= 360.0 - 1e-9; }
  bool is_zero() const { return min_deg == 0.0 && max_deg == 0.0; }
  // True when every angle of `inner` is an angle of this range.
  bool covers(const AngleRange& inner) const;
};

// Parses "MIN:MAX" (or a single "A" for A:A); throws InputError naming `what`
// on bad text, MIN > MAX, or a span over 360 degrees.
AngleRange parse_angle_range(const std::string& text, const std::string& what = "angles");
void validate(const AngleRange& r, const std::string& what = "angles");

// Wraps an angle into (-180, 180].
double wrap_deg(double a);

}  // namespace multiscope::match
