#pragma once
// Deterministic synthetic textures and placements, for examples, tests and
// benchmarks (the simulator renders real scenes; these are matcher fixtures).
#include <cstdint>
#include <opencv2/core.hpp>

namespace multiscope::image {

// Band-limited random texture: white noise blurred by a Gaussian of sigma_px,
// stretched to grey levels [lo, hi]. Same seed, same image.
cv::Mat random_texture(cv::Size size, uint64_t seed, double sigma_px = 2.0, int lo = 20, int hi = 235);

// Renders `src` into a dst_size image so that src point (sx, sy) lands on
// (dx, dy), turned by angle_deg counter-clockwise on screen (bilinear,
// replicated border).
cv::Mat place(const cv::Mat& src, cv::Size dst_size, double sx, double sy, double dx, double dy, double angle_deg);

}  // namespace multiscope::image
