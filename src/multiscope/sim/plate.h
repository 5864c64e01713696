#pragma once
// The stage plate's texture, as each camera sees it.
//
// The texture is a sum of three octaves of band-limited noise (features of
// about 4, 16 and 64 um texels), each a periodic tile with a box mip pyramid,
// so every zoom finds detail at its own scale and none aliases: a view reads
// each octave from the mip level whose texels are closest to its pixels. The
// tiles' periods (4 to 16 mm) exceed the high and low zoom fields of view, so
// no view sees the plate repeat where it could see that octave.
//
// Rendering all octaves per frame costs a warp per octave and view, so at
// construction each camera gets a cache: the plate as it sees it at stage 0,
// over the field of view plus the cached travel. A stage move s is a
// translation of that image by A s pixels (A the view's linear part), done
// with one bilinear pass. Outside the cached travel the octaves are warped
// directly (same texture, a few ms slower).
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/geometry/view_geometry.h"
#include "multiscope/sim/scene.h"

namespace multiscope::sim {

class PlateRenderer {
 public:
  PlateRenderer(const Plate& plate, uint64_t seed, const std::vector<geometry::ViewGeometry>& views);

  // Radiance of the plate in view `camera` with the stage at stage_um
  // (CV_32F, the view's size).
  void render(int camera, cv::Point2d stage_um, cv::Mat& out32f) const;
  // The same without the cache: origin_px is the view pixel of out's (0, 0).
  void render_direct(int camera, cv::Point2d stage_um, cv::Point origin_px, cv::Size size, cv::Mat& out32f) const;

 private:
  struct Octave {
    double texel_um = 0;
    double weight = 0;          // grey levels (contrast folded in)
    std::vector<cv::Mat> mips;  // CV_32F, zero mean, periodic
  };
  struct Cache {
    cv::Mat grey8;  // the plate seen at stage 0, view pixels (-margin .. size + margin)
    cv::Point margin_px;
  };
  int mip_level(const Octave& o, int camera) const;

  Plate plate_;
  std::vector<geometry::ViewGeometry> views_;
  std::vector<cv::Matx23d> um_from_px_;
  std::vector<Octave> octaves_;
  std::vector<Cache> caches_;
};

}  // namespace multiscope::sim
