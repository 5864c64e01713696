#pragma once
// The camera between the optics and the frame: per-pixel gain (with
// vignetting) and offset (with periodic noise) precomputed as maps, then
// read and shot noise, rounding and saturation, all in one pass.
#include <cstdint>
#include <opencv2/core.hpp>

#include "multiscope/sim/optics.h"

namespace multiscope::sim {

class SensorModel {
 public:
  explicit SensorModel(const CameraOptics& camera);

  // radiance32f (grey levels, the view's size) -> CV_8U frame. Noise is drawn
  // from noise_seed alone (rows are seeded independently), so the same seed
  // gives the same bytes.
  void expose(const cv::Mat& radiance32f, uint64_t noise_seed, bool photometry, bool sensor, cv::Mat& frame8) const;

 private:
  cv::Mat gain_map_;    // gain x vignetting, CV_32F
  cv::Mat offset_map_;  // offset + periodic noise, CV_32F
  float read_variance_ = 0, shot_noise_ = 0;
};

}  // namespace multiscope::sim
