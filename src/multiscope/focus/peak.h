#pragma once
// Where a sharpness curve peaks between its samples. Near its peak a focus
// curve is close to a Gaussian in z (a defocus blur's variance grows with
// the square of the distance to focus), so the peak is the vertex of a
// parabola through the logarithms of the samples around the best one; with
// a sample <= 0 the parabola goes through the values themselves.
#include <vector>

namespace multiscope::focus {

struct Peak {
  int index = -1;          // the best sample
  double position = 0;     // interpolated, in the samples' units
  bool bracketed = false;  // the best sample has a lower one on each side (else position = its position)
};

// x strictly ascending, one s per x (InputError otherwise, or when empty).
// The vertex of the parabola through the best sample and its neighbours,
// kept between those neighbours.
Peak interpolate_peak(const std::vector<double>& x, const std::vector<double>& s);

// Least squares parabola through (x, log s) of the samples (all s > 0):
// ln s = a + b (x - x0) + c (x - x0)^2.
struct LogParabola {
  bool ok = false;    // at least three distinct x and a maximum (c < 0)
  double vertex = 0;  // x of the maximum
  double width = 0;   // the Gaussian's sigma: 1 / sqrt(-2 c)
  double peak = 0;    // s at the vertex
};
LogParabola fit_log_parabola(const std::vector<double>& x, const std::vector<double>& s);

}  // namespace multiscope::focus
