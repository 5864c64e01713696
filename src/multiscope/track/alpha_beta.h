#pragma once
// Constant-velocity alpha-beta filter for one coordinate: the tracker's
// predictor in world micrometres (and degrees for the angle).
namespace multiscope::track {

struct AlphaBeta {
  double alpha = 0.85;  // share of the residual taken into the position
  double beta = 0.5;    // ... into the velocity (per frame)
  double x = 0, v = 0;  // state: value and rate per second
  bool initialised = false;

  double predict(double dt_s) const { return x + v * dt_s; }
  void reset(double value) { x = value, v = 0, initialised = true; }
  // Folds a measurement taken dt_s after the last update into the state.
  void update(double measured, double dt_s) {
    if (!initialised) return reset(measured);
    const double pred = predict(dt_s), r = measured - pred;
    x = pred + alpha * r;
    if (dt_s > 0) v += beta * r / dt_s;
  }
  // No measurement: carry the prediction forward.
  void coast(double dt_s) { x = predict(dt_s); }
};

}  // namespace multiscope::track
