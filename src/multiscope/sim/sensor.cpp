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
  frame8.create(radiance.size(), CV_8U);
  const bool noisy = sensor && (read_variance_ > 0 || shot_noise_ > 0);
  const float* table = normal_quantiles().data();
  const int W = radiance.cols;
  for (int y = 0; y < radiance.rows; ++y) {
    const float* r = radiance.ptr<float>(y);
    const float* g = gain_map_.ptr<float>(y);
    const float* o = offset_map_.ptr<float>(y);
    uchar* out = frame8.ptr<uchar>(y);
    if (!photometry && !noisy) {
      for (int x = 0; x < W; ++x) out[x] = cv::saturate_cast<uchar>(r[x]);
      continue;
    }
    if (!noisy) {
      for (int x = 0; x < W; ++x) out[x] = cv::saturate_cast<uchar>(r[x] * g[x] + o[x]);
      continue;
    }
    // One stream per row: rows (and cameras, frames) are independent of
    // the order they are drawn in. 64 random bits give four samples.
    Rng rng(stream_seed(noise_seed, uint64_t(y)));
    for (int x0 = 0; x0 < W; x0 += 4) {
      uint64_t bits = rng.next();
      for (int x = x0; x < std::min(x0 + 4, W); ++x, bits >>= 16) {
        // Shot noise grows with the collected light, not with the offset.
        const float light = photometry ? r[x] * g[x] : r[x];
        const float variance = read_variance_ + shot_noise_ * std::max(light, 0.f);
        const float signal = photometry ? light + o[x] : light;
        out[x] = cv::saturate_cast<uchar>(signal + std::sqrt(variance) * table[bits & 0xFFFF]);
      }
    }
  }
}

}  // namespace multiscope::sim
