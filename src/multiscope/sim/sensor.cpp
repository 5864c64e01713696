#include "multiscope/sim/sensor.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "multiscope/sim/random.h"

namespace multiscope::sim {

SensorModel::SensorModel(const CameraOptics& cam)
    : read_variance_(float(cam.read_noise_sigma * cam.read_noise_sigma)), shot_noise_(float(cam.shot_noise)) {
  const cv::Size size = cam.truth.size_px;
  gain_map_.create(size, CV_32F);
  offset_map_.create(size, CV_32F);
  // Vignetting: a quadratic fall-off about the optical axis (where the world
  // origin lands), reaching `vignetting` at the farthest image corner.
  const cv::Point2d axis = cam.truth.center_px();
  double r2_max = 0;
  for (double cx : {-0.5, size.width - 0.5})
    for (double cy : {-0.5, size.height - 0.5})
      r2_max = std::max(r2_max, (cx - axis.x) * (cx - axis.x) + (cy - axis.y) * (cy - axis.y));
  for (int y = 0; y < size.height; ++y) {
    float* g = gain_map_.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      const double r2 = ((x - axis.x) * (x - axis.x) + (y - axis.y) * (y - axis.y)) / r2_max;
      g[x] = float(cam.gain * (1.0 - cam.vignetting * r2));
    }
  }
  // Periodic noise: sin(a(x) + b(y)) = sin a cos b + cos a sin b, from
  // per-column and per-row tables.
  offset_map_.setTo(cam.offset);
  constexpr double kTwoPi = 6.283185307179586;
  std::vector<double> sa(size_t(size.width)), ca(size_t(size.width));
  for (const Grating& gr : cam.periodic) {
    for (int x = 0; x < size.width; ++x) {
      const double a = kTwoPi * gr.frequency_cyc_per_px.x * x;
      sa[size_t(x)] = gr.amplitude * std::sin(a), ca[size_t(x)] = gr.amplitude * std::cos(a);
    }
    for (int y = 0; y < size.height; ++y) {
      const double b = kTwoPi * gr.frequency_cyc_per_px.y * y + gr.phase_rad, sb = std::sin(b), cb = std::cos(b);
      float* o = offset_map_.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) o[x] += float(sa[size_t(x)] * cb + ca[size_t(x)] * sb);
    }
  }
}

void SensorModel::expose(const cv::Mat& radiance, uint64_t noise_seed, bool photometry, bool sensor,
                         cv::Mat& frame8) const {
  CV_Assert(radiance.type() == CV_32F && radiance.size() == gain_map_.size());
  const bool noisy = sensor && (read_variance_ > 0 || shot_noise_ > 0);
  if (!photometry && !noisy) {
    radiance.convertTo(frame8, CV_8U);  // rounds and saturates as saturate_cast<uchar>
    return;
  }
  const float* table = normal_quantiles().data();
  const int W = radiance.cols;
  // The grey levels in float, then one rounding and saturating pass over the
  // whole frame (as saturate_cast<uchar> per pixel, but vectorised).
  cv::Mat grey(radiance.size(), CV_32F);
  std::vector<float> normal(size_t(W) + 3);
  const float rv = read_variance_, sn = shot_noise_;
  for (int y = 0; y < radiance.rows; ++y) {
    const float* r = radiance.ptr<float>(y);
    const float* g = gain_map_.ptr<float>(y);
    const float* o = offset_map_.ptr<float>(y);
    float* v = grey.ptr<float>(y);
    if (!noisy) {
#pragma omp simd
      for (int x = 0; x < W; ++x) v[x] = r[x] * g[x] + o[x];
      continue;
    }
    // One stream per row: rows (and cameras, frames) are independent of
    // the order they are drawn in. 64 random bits give four samples.
    Rng rng(stream_seed(noise_seed, uint64_t(y)));
    float* n = normal.data();
    for (int x0 = 0; x0 < W; x0 += 4) {
      uint64_t bits = rng.next();
      for (int k = 0; k < 4; ++k, bits >>= 16) n[x0 + k] = table[bits & 0xFFFF];
    }
    if (photometry) {
#pragma omp simd
      for (int x = 0; x < W; ++x) {
        // Shot noise grows with the collected light, not with the offset.
        const float light = r[x] * g[x];
        v[x] = (light + o[x]) + std::sqrt(rv + sn * std::max(light, 0.f)) * n[x];
      }
    } else {
#pragma omp simd
      for (int x = 0; x < W; ++x) v[x] = r[x] + std::sqrt(rv + sn * std::max(r[x], 0.f)) * n[x];
    }
  }
  grey.convertTo(frame8, CV_8U);
}

}  // namespace multiscope::sim
