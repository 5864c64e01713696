#pragma once
// Where a stage may go and how fast: the travel of each axis and the speed
// limit (the paper's Nanomotors: 5 mm travel, 1 mm/s). A rig's stage section,
// a controller's own limits and the simulated stage all speak this.
#include <string>

namespace multiscope::stage {

struct StageTravel {
  double x_min_um = -2500, x_max_um = 2500;
  double y_min_um = -2500, y_max_um = 2500;
  double z_min_um = 0, z_max_um = 5000;
  double max_speed_um_s = 1000;
  bool contains(double x_um, double y_um) const {
    return x_um >= x_min_um && x_um <= x_max_um && y_um >= y_min_um && y_um <= y_max_um;
  }
};

}  // namespace multiscope::stage
