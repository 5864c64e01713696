#include "multiscope/sim/optics.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "multiscope/common/error.h"

namespace multiscope::sim {

namespace {

constexpr double kUmPerPxAtZoom1 = 14.39;  // Table 3: 1000 um = 69.5 px at zoom 1.0
const cv::Size kSensor{640, 480};
const cv::Point2d kImageCentre{(640 - 1) / 2.0, (480 - 1) / 2.0};

CameraOptics ideal_camera(const char* name, double nominal_zoom, double actual_zoom, double rotation_deg,
                          cv::Point2d centre_px) {
  CameraOptics c;
  c.truth = geometry::ViewGeometry::from_parameters(name, nominal_zoom, kSensor, kUmPerPxAtZoom1 / actual_zoom,
                                                    rotation_deg, centre_px);
  return c;
}

void check(bool ok, const std::string& camera, const std::string& what) {
  if (!ok) throw InputError("optics: camera '" + camera + "': " + what);
}

}  // namespace

double CameraOptics::defocus_sigma_px(double z_um) const {
  if (!std::isfinite(depth_of_field_um)) return 0.0;
  // Capped: beyond 40 px an object is a smudge anyway, and the filter's cost grows with sigma.
  return std::min(2.0 * std::abs(z_um - focus_z_um) / depth_of_field_um, 40.0);
}

OpticsPreset paper_optics() {
  OpticsPreset p;
  p.name = "paper";
  p.cameras = {ideal_camera("low", 1.0, 1.0, 0.0, kImageCentre), ideal_camera("mid", 1.5, 1.5, 0.0, kImageCentre),
               ideal_camera("high", 3.0, 3.0, 0.0, kImageCentre)};
  return p;
}

OpticsPreset realistic_optics() {
  OpticsPreset p;
  p.name = "realistic";
  // Actual zoom ratios are the paper's measured ones (Table 2: 1.50247, 2.99956).
  // Brightness falls with magnification (less light per pixel), as the
  // paper's histograms do: with its black reference of 30 and white
  // references of none, 150 and 110 (§3.1), the brightest parts (leads) reach
  // about 235, 150 and 110. Periodic noise differs per camera and grabber.
  CameraOptics lo = ideal_camera("low", 1.0, 1.0, 0.6, kImageCentre + cv::Point2d(3.4, -2.3));
  lo.gain = 0.95, lo.offset = 30, lo.vignetting = 0.12;
  lo.periodic = {{3.0, {0.0, 0.080}, 0.3}, {2.0, {0.110, 0.050}, 1.1}};
  lo.read_noise_sigma = 1.8, lo.shot_noise = 0.04, lo.depth_of_field_um = 1800;

  CameraOptics mid = ideal_camera("mid", 1.5, 1.5025, -0.45, kImageCentre + cv::Point2d(-2.6, 1.9));
  mid.gain = 0.55, mid.offset = 30, mid.vignetting = 0.18;
  mid.periodic = {{2.5, {0.0, 0.100}, 0.7}, {2.0, {0.070, -0.090}, 2.0}};
  mid.read_noise_sigma = 2.0, mid.shot_noise = 0.05, mid.depth_of_field_um = 700;

  CameraOptics hi = ideal_camera("high", 3.0, 2.9996, 0.0, kImageCentre);  // the reference view
  hi.gain = 0.37, hi.offset = 30, hi.vignetting = 0.25;
  hi.periodic = {{3.0, {0.0, 0.125}, 1.5}, {1.5, {0.090, 0.0}, 0.2}};
  hi.read_noise_sigma = 2.2, hi.shot_noise = 0.06, hi.depth_of_field_um = 250;

  p.cameras = {lo, mid, hi};
  return p;
}

OpticsPreset optics_preset(const std::string& name) {
  if (name == "paper") return paper_optics();
  if (name == "realistic") return realistic_optics();
  throw InputError("unknown optics preset '" + name + "' (expected 'paper' or 'realistic')");
}

void validate(const OpticsPreset& optics) {
  if (optics.cameras.empty()) throw InputError("optics '" + optics.name + "': no cameras");
  std::set<std::string> names;
  for (const CameraOptics& c : optics.cameras) {
    const std::string& n = c.truth.name;
    check(!n.empty(), "(unnamed)", "empty name");
    check(names.insert(n).second, n, "duplicate name");
    check(c.truth.size_px.width > 0 && c.truth.size_px.height > 0, n, "image size must be positive");
    check(c.truth.size_px.width <= 16384 && c.truth.size_px.height <= 16384, n, "image size above 16384 px");
    const cv::Matx23d& m = c.truth.px_from_um;
    bool finite = true;
    for (int i = 0; i < 6; ++i) finite = finite && std::isfinite(m.val[i]);
    check(finite, n, "geometry is not finite");
    const double det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
    check(std::abs(det) > 1e-12 && std::isfinite(c.truth.um_per_px()), n, "um_per_px must be positive");
    check(std::isfinite(c.gain) && c.gain > 0, n, "gain must be positive");
    check(std::isfinite(c.offset), n, "offset must be finite");
    check(c.vignetting >= 0 && c.vignetting < 1, n, "vignetting must be in [0, 1)");
    for (const Grating& g : c.periodic) {
      check(std::isfinite(g.amplitude) && g.amplitude >= 0, n, "grating amplitude must be >= 0");
      check(std::isfinite(g.phase_rad), n, "grating phase must be finite");
      check(std::abs(g.frequency_cyc_per_px.x) < 0.5 && std::abs(g.frequency_cyc_per_px.y) < 0.5, n,
            "grating frequency must be below 0.5 cycles/px");
    }
    check(std::isfinite(c.read_noise_sigma) && c.read_noise_sigma >= 0, n, "read_noise_sigma must be >= 0");
    check(std::isfinite(c.shot_noise) && c.shot_noise >= 0, n, "shot_noise must be >= 0");
    check(c.depth_of_field_um > 0 && !std::isnan(c.depth_of_field_um), n, "depth_of_field_um must be positive");
    check(std::isfinite(c.focus_z_um), n, "focus_z_um must be finite");
  }
}

}  // namespace multiscope::sim
