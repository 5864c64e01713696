#include "multiscope/filter/histogram.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "multiscope/common/error.h"

namespace multiscope::filter {

Histogram compute_histogram(const cv::Mat& grey8) {
  if (grey8.empty() || grey8.type() != CV_8UC1) throw InputError("histogram: expected a non-empty 8-bit grey image");
  Histogram h;
  // Four interleaved counts: runs of equal grey levels would otherwise make
  // each increment wait for the previous one.
  std::vector<uint32_t> part(4 * 256, 0);
  for (int y = 0; y < grey8.rows; ++y) {
    const uchar* p = grey8.ptr<uchar>(y);
    int x = 0;
    for (; x + 4 <= grey8.cols; x += 4) {
      ++part[p[x]];
      ++part[256 + p[x + 1]];
      ++part[512 + p[x + 2]];
      ++part[768 + p[x + 3]];
    }
    for (; x < grey8.cols; ++x) ++part[p[x]];
    if ((y & 1023) == 1023)  // keep the 32-bit counts far from overflowing
      for (int i = 0; i < 4 * 256; ++i) h.bins[i % 256] += part[i], part[i] = 0;
  }
  for (int i = 0; i < 4 * 256; ++i) h.bins[i % 256] += part[i];
  HistogramStats& s = h.stats;
  double sum = 0, sum2 = 0;
  for (int g = 0; g < 256; ++g) {
    s.pixels += h.bins[g];
    sum += double(g) * double(h.bins[g]);
    sum2 += double(g) * double(g) * double(h.bins[g]);
  }
  const double n = double(s.pixels);
  s.mean = sum / n;
  s.std = std::sqrt(std::max(0.0, sum2 / n - s.mean * s.mean));
  s.min = percentile_level(h.bins, 0);
  s.max = percentile_level(h.bins, 100);
  s.p1 = percentile_level(h.bins, 1);
  s.p50 = percentile_level(h.bins, 50);
  s.p99 = percentile_level(h.bins, 99);
  return h;
}

int percentile_level(const std::array<uint64_t, 256>& bins, double percent) {
  uint64_t total = 0;
  for (uint64_t b : bins) total += b;
  if (total == 0) return 0;
  // Ceil, so that 50 % of an even count is the lower median; at least one pixel.
  const double want = std::max(1.0, std::ceil(percent / 100.0 * double(total) - 1e-9));
  uint64_t cum = 0;
  for (int g = 0; g < 256; ++g) {
    cum += bins[g];
    if (double(cum) >= want) return g;
  }
  return 255;
}

}  // namespace multiscope::filter
