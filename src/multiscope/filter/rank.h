#pragma once
// Rank filters (paper Fig. 7): each pixel becomes the given percentile of its
// square neighbourhood (replicated border). Median, minimum and maximum go to
// OpenCV; any other percentile to a sliding histogram.
#include <opencv2/core.hpp>

namespace multiscope::filter {

// size_px: odd window side >= 1. percent 0..100: the value of rank
// round(percent / 100 * (n - 1)) among the n = size^2 sorted values (50 = the
// median, 0 = the minimum, 100 = the maximum). Throws InputError on bad input.
cv::Mat rank_filter(const cv::Mat& grey8, int size_px, double percent);

}  // namespace multiscope::filter
