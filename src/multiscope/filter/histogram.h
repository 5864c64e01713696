#pragma once
// The 256-bin grey-level histogram and its statistics: what the operator reads
// to set gain and black/white references (paper §3.1, Fig. 4).
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>

namespace multiscope::filter {

struct HistogramStats {
  uint64_t pixels = 0;
  double mean = 0, std = 0;  // grey levels; std is the population deviation
  int min = 0, max = 0;
  int p1 = 0, p50 = 0, p99 = 0;  // percentile levels, see percentile_level
};

struct Histogram {
  std::array<uint64_t, 256> bins{};
  HistogramStats stats;
};

// Histogram of an 8-bit grey image (any other type: InputError).
Histogram compute_histogram(const cv::Mat& grey8);

// The smallest grey level g with at least `percent` % of the pixels <= g (and
// at least one): 0 % is the minimum, 100 % the maximum, 50 % the lower median.
// An empty histogram gives 0.
int percentile_level(const std::array<uint64_t, 256>& bins, double percent);

}  // namespace multiscope::filter
