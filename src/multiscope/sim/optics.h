#pragma once
// What each simulated camera is: its true geometry (pixel <-> world um) and
// the photometric and sensor effects between the scene's radiance and the
// 8-bit frame. Two presets: `paper` (the paper's ideal rig) and `realistic`
// (what a real rig adds: misaligned centres, small rotations, zoom ratios off
// nominal, per-camera brightness, vignetting, periodic and sensor noise,
// finite depth of field).
#include <limits>
#include <string>
#include <vector>

#include "multiscope/geometry/view_geometry.h"

namespace multiscope::sim {

// One sinusoid of periodic (fixed-pattern) noise: amplitude * sin(2 pi (fu u + fv v) + phase)
// at pixel (u, v). The paper removes such noise with a 0/1 mask in the frequency domain.
struct Grating {
  double amplitude = 0;                    // grey levels
  cv::Point2d frequency_cyc_per_px{0, 0};  // (fu, fv), |f| < 0.5 to stay below Nyquist
  double phase_rad = 0;
};

struct CameraOptics {
  geometry::ViewGeometry truth;  // the view's true geometry (what calibration should find)
  // Frame grey = gain * vignetting(u, v) * radiance + offset + periodic + noise, saturated to 0..255.
  double gain = 1.0;
  double offset = 0.0;      // grey levels
  double vignetting = 0.0;  // fractional fall-off at the image corners (0.2 = corners at 80 %)
  std::vector<Grating> periodic;
  double read_noise_sigma = 0.0;  // grey levels, Gaussian
  double shot_noise = 0.0;        // noise variance per grey level of signal (Poisson-like)
  // Defocus: a surface at world height z is blurred by a Gaussian of
  // sigma = 2 |z - focus_z_um| / depth_of_field_um pixels, i.e. the depth of
  // field is the height range over which the blur stays within 1 px. The
  // focal plane is fixed to the optics (world z: 0 is the plate with the
  // stage's z at 0, up is towards the objectives; scene.h).
  double depth_of_field_um = std::numeric_limits<double>::infinity();
  double focus_z_um = 0.0;

  // Blur sigma in this view's pixels for a surface at world height z_um (at most 40).
  double defocus_sigma_px(double z_um) const;
};

struct OpticsPreset {
  std::string name;
  std::vector<CameraOptics> cameras;  // ascending zoom; the last is the reference (world origin at its centre)
};

// The paper's rig: three coaxial 640x480 cameras at zoom 1.0, 1.5, 3.0,
// 14.39 um/px at zoom 1.0 (Table 3: 1000 um = 69.5 px), centres at
// (319.5, 239.5), no rotation, gain 1, offset 0, no noise, infinite depth of field.
OpticsPreset paper_optics();
// The same cameras as a real rig has them (docs/sim.md lists the values).
OpticsPreset realistic_optics();
// "paper" or "realistic"; anything else is an InputError.
OpticsPreset optics_preset(const std::string& name);
// Throws InputError naming the camera and the bad value (sizes, scales, DOF, noise).
void validate(const OpticsPreset& optics);

}  // namespace multiscope::sim
