#pragma once
// Focus measures: how sharp an 8-bit grey image is, over a region of
// interest, a mask, or both (docs/focus.md). Each is a mean over the pixels
// counted, so regions of different sizes compare:
//
//   normalized_variance    variance / mean (Groen et al.): contrast, in grey levels
//   tenengrad              mean squared 3x3 Sobel gradient, gx^2 + gy^2
//   variance_of_laplacian  variance of the 4-neighbour Laplacian
//   brenner                mean squared difference two pixels apart, both directions
//   normalized_tenengrad   tenengrad / (64 variance), each less its share of the
//                          8-bit rounding noise: the image's mean squared spatial
//                          frequency in (rad/px)^2; the same for a * I + b, any
//                          gain a and offset b, so a brighter or darker frame of
//                          the same focus scores the same
//
// `automatic` is normalized_tenengrad: a stack taken at different exposures
// ranks by focus, not by brightness.
//
// One pass over the region; the 3x3 neighbourhood of every counted pixel
// must be inside the image, so pixels on the image's border are not counted.
// AVX2 where the CPU has it (MULTISCOPE_SIMD=sse2 or scalar forces the
// portable loop); the results are the same integers on every path.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace multiscope::focus {

enum class Measure { automatic, normalized_variance, tenengrad, variance_of_laplacian, brenner, normalized_tenengrad };

// "auto", "normalized_variance", "tenengrad", "variance_of_laplacian", "brenner", "normalized_tenengrad".
std::string to_string(Measure m);
// InputError naming the value and the known names.
Measure measure_from_string(const std::string& name);
// Every measure but automatic, in declaration order.
const std::vector<Measure>& all_measures();
// The measure `automatic` stands for; any other is itself.
Measure resolve(Measure m);

// Where to measure: roi (empty = the whole image) and, optionally, a mask of
// the image's size (CV_8U, non-zero = counted), both at once when both are given.
struct Region {
  cv::Rect roi;
  cv::Mat mask;
};

// Sharpness of `image` (CV_8UC1). InputError for an empty or non-8-bit-grey
// image, an ROI not wholly inside it, a mask of another size or type, or a
// region with no pixel whose 3x3 neighbourhood is inside the image. A region
// with no contrast scores 0.
double sharpness(const cv::Mat& image, Measure m = Measure::automatic, const Region& region = {});

// The sums every measure is made of, over the counted pixels (exposed for
// the tests and the benchmark; integers, so every kernel gives the same).
struct FocusSums {
  int64_t n = 0;  // pixels counted
  int64_t sum = 0, sum_sq = 0;
  int64_t sobel_sq = 0;  // gx^2 + gy^2
  int64_t lap = 0, lap_sq = 0;
  int64_t brenner_sq = 0;
};
// What `m` needs of the sums (others stay 0).
FocusSums focus_sums(const cv::Mat& image, Measure m, const Region& region = {});
// The measure from its sums.
double measure_from_sums(Measure m, const FocusSums& s);

}  // namespace multiscope::focus
