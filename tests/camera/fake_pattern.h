#pragma once
// What Aravis's fake cameras (in-process and GigE Vision) draw, from its
// documentation of the fake: a diagonal ramp that moves with the frame id,
// value(x, y) = ((x + y + id) % 255) * scale, clamped to 8 bits, with
// scale = 1 + gain + log10(exposure_us / 10000); Mono16 draws
// (256 (x + y + id)) % 65535 times the scale, clamped to 16 bits.
#include <algorithm>
#include <opencv2/core.hpp>

namespace multiscope::testing {

// The frame id (1..65535) whose ramp is `img` pixel for pixel, or -1.
// Mono16 frames are compared as the source delivers them: the top 8 bits.
inline int fake_frame_id(const cv::Mat& img, double scale = 1.0, bool mono16 = false) {
  auto expected = [&](int x, int y, int id) {
    if (mono16) return int(std::clamp(double(256L * (x + y + id) % 65535) * scale, 0.0, 65535.0)) >> 8;
    return int(std::clamp(double((x + y + id) % 255) * scale, 0.0, 255.0));
  };
  if (img.empty() || img.type() != CV_8UC1) return -1;
  for (int id = 1; id <= 65535; ++id) {
    bool all = true;
    for (int y = 0; y < img.rows && all; ++y)
      for (int x = 0; x < img.cols && all; ++x) all = img.at<uint8_t>(y, x) == expected(x, y, id);
    if (all) return id;
  }
  return -1;
}

}  // namespace multiscope::testing
