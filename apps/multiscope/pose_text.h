#pragma once
// "x,y,angle" on the command line: a pose on the plate (um, um, degrees
// counter-clockwise), as --place and --to take it.
#include <cmath>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>

#include "multiscope/common/error.h"

namespace multiscope::cli {

// InputError naming the option and the form when the text is not three finite numbers.
inline cv::Point3d parse_pose_text(const std::string& text, const std::string& option) {
  std::istringstream s(text);
  cv::Point3d p;
  char c1 = 0, c2 = 0;
  std::string rest;
  if (!(s >> p.x >> c1 >> p.y >> c2 >> p.z) || c1 != ',' || c2 != ',' || (s >> rest) || !std::isfinite(p.x) ||
      !std::isfinite(p.y) || !std::isfinite(p.z))
    throw InputError(option + " " + text + ": not x_um,y_um,angle_deg");
  return p;
}

}  // namespace multiscope::cli
