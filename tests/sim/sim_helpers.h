#pragma once
// Shared helpers of the simulator tests: a grey-mass centroid and small scenes.
#include <opencv2/core.hpp>

#include "multiscope/sim/scene.h"

namespace multiscope::sim::testing {

// Centroid of the dark mass, background - image (CV_32F radiance). Signed,
// so that it is linear in the image: an IC has a dark body and bright leads
// and marking, and |image - background| would fold where they mix in a pixel,
// biasing the centroid by a few hundredths of a pixel. The part's dark body
// outweighs its bright leads, so the mass stays well away from zero.
inline cv::Point2d centroid(const cv::Mat& radiance, double background) {
  double m = 0, mx = 0, my = 0;
  for (int y = 0; y < radiance.rows; ++y) {
    const float* r = radiance.ptr<float>(y);
    for (int x = 0; x < radiance.cols; ++x) {
      const double w = background - r[x];
      m += w, mx += w * x, my += w * y;
    }
  }
  return {mx / m, my / m};
}

// One part on a flat plate (no texture: the centroid sees only the part).
inline Scene flat_scene(PlacedPart part) {
  Scene s;
  s.plate.contrast_grey = 0;
  s.parts = {part};
  return s;
}

inline PlacedPart part_at(double x_um, double y_um, double angle_deg = 0, bool marking = true) {
  PlacedPart p;
  p.x_um = x_um, p.y_um = y_um, p.angle_deg = angle_deg;
  p.spec.marking = marking;
  return p;
}

}  // namespace multiscope::sim::testing
