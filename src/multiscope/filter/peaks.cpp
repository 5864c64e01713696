#include "multiscope/filter/peaks.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "multiscope/filter/spectrum.h"

namespace multiscope::filter {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Log power at any integer frequency (k, l), through the conjugate when it
// falls outside the stored half.
struct HalfPlane {
  const cv::Mat& m;
  int w, h;
  float at(int k, int l) const {
    k = ((k % w) + w) % w;
    l = ((l % h) + h) % h;
    if (k > w / 2) k = w - k, l = (h - l) % h;
    return m.at<float>(l, k);
  }
};

struct Candidate {
  float excess;
  int k, l;
};

// Means of 4x4 blocks (the last row and column of blocks partial): the
// local background at a quarter of the resolution, ten times cheaper than a
// full-resolution box filter of the same reach.
void block_means(const cv::Mat& a, cv::Mat& c) {
  const int h = a.rows, w = a.cols, ch = (h + 3) / 4, cw = (w + 3) / 4;
  c.create(ch, cw, CV_32F);
  std::vector<float> acc(w);
  for (int by = 0; by < ch; ++by) {
    std::fill(acc.begin(), acc.end(), 0.f);
    const int y0 = by * 4, y1 = std::min(h, y0 + 4);
    for (int y = y0; y < y1; ++y) {
      const float* p = a.ptr<float>(y);
      for (int x = 0; x < w; ++x) acc[x] += p[x];
    }
    float* o = c.ptr<float>(by);
    for (int bx = 0; bx < cw; ++bx) {
      const int x0 = bx * 4, x1 = std::min(w, x0 + 4);
      float s = 0;
      for (int x = x0; x < x1; ++x) s += acc[x];
      o[bx] = s / float((y1 - y0) * (x1 - x0));
    }
  }
}

// Sub-bin offset of the vertex of the parabola through three samples.
float vertex(float a, float b, float c) {
  const float den = a - 2 * b + c;
  return den < 0 ? std::clamp(0.5f * (a - c) / den, -0.5f, 0.5f) : 0.f;
}
}  // namespace

SpectralPeak make_peak(double u_bins, double v_bins, cv::Size size) {
  if (u_bins < 0 || (u_bins == 0 && v_bins < 0)) u_bins = -u_bins, v_bins = -v_bins;
  SpectralPeak p;
  p.u_bins = u_bins + 0.0;  // no negative zero in the output
  p.v_bins = v_bins + 0.0;
  const double fx = u_bins / size.width, fy = v_bins / size.height;
  p.freq_cyc_per_px = std::hypot(fx, fy);
  p.period_px = p.freq_cyc_per_px > 0 ? 1.0 / p.freq_cyc_per_px : 0.0;
  double a = std::atan2(-fy, fx) * 180.0 / kPi;  // y is down on screen
  if (a < 0) a += 180.0;
  if (a >= 180.0) a -= 180.0;
  p.angle_deg = a;
  return p;
}

std::vector<SpectralPeak> find_peaks(const cv::Mat& logpow, cv::Size transform_size, cv::Size image_size,
                                     const PeakSearchOptions& o, double merge_bins, cv::Mat& background) {
  const int w = transform_size.width, h = transform_size.height, hw = w / 2 + 1;
  CV_Assert(logpow.type() == CV_32F && logpow.rows == h && logpow.cols == hw);
  const int reach = 8;  // of the row and column means
  cv::Mat blocks;
  block_means(logpow, blocks);
  cv::blur(blocks, background, cv::Size(5, 5), cv::Point(-1, -1), cv::BORDER_REFLECT);
  const float need = float(o.threshold_db * std::log(10.0) / 10.0);  // dB of power -> nats
  const double fmin2 = o.min_freq_cyc_per_px * o.min_freq_cyc_per_px;
  const HalfPlane lp{logpow, w, h};
  // Mean along the row (or column) through (k, l), the 5 central bins left out.
  auto line_mean = [&](int k, int l, int dk, int dl) {
    double s = 0;
    for (int i = 3; i <= reach; ++i) s += lp.at(k + i * dk, l + i * dl) + lp.at(k - i * dk, l - i * dl);
    return float(s / (2 * (reach - 2)));
  };
  std::vector<Candidate> cands;
  for (int l = 0; l < h; ++l) {
    const float* L = logpow.ptr<float>(l);
    const float* B = background.ptr<float>(l / 4);
    const int v = signed_v(l, h);
    const double fy2 = double(v) * v / (double(h) * h);
    for (int k = 0; k < hw; ++k) {
      if (L[k] - B[k / 4] < need) continue;
      // On the self-conjugate columns keep one of each pair.
      if ((k == 0 || (w % 2 == 0 && k == w / 2)) && v < 0) continue;
      if (double(k) * k / (double(w) * w) + fy2 < fmin2) continue;
      bool is_max = true;
      for (int dl = -2; dl <= 2 && is_max; ++dl)
        for (int dk = -2; dk <= 2 && is_max; ++dk)
          if ((dk || dl) && lp.at(k + dk, l + dl) > L[k]) is_max = false;
      if (!is_max) continue;
      // A line through the spectrum fluctuates by a few dB along itself; a
      // peak on it must stand out of it by half the threshold.
      const float line = std::max(line_mean(k, l, 1, 0), line_mean(k, l, 0, 1));
      if (L[k] - line >= 0.5f * need) cands.push_back({L[k] - B[k / 4], k, l});
    }
  }
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& c) { return a.excess > c.excess; });
  const double to_u = double(image_size.width) / w, to_v = double(image_size.height) / h;
  std::vector<SpectralPeak> peaks;
  for (const Candidate& c : cands) {
    if (int(peaks.size()) >= o.max_peaks) break;
    const float l0 = lp.at(c.k, c.l);
    const double u = (c.k + vertex(lp.at(c.k - 1, c.l), l0, lp.at(c.k + 1, c.l))) * to_u;
    const double v = (signed_v(c.l, h) + vertex(lp.at(c.k, c.l - 1), l0, lp.at(c.k, c.l + 1))) * to_v;
    bool merged = false;
    for (const SpectralPeak& p : peaks)
      for (double s : {1.0, -1.0}) {
        const double du = std::remainder(u - s * p.u_bins, image_size.width);
        const double dv = std::remainder(v - s * p.v_bins, image_size.height);
        merged = merged || std::hypot(du, dv) <= merge_bins;
      }
    if (merged) continue;
    SpectralPeak p = make_peak(u, v, image_size);
    p.strength_db = c.excess * 10.0 / std::log(10.0);
    peaks.push_back(p);
  }
  return peaks;
}

}  // namespace multiscope::filter
