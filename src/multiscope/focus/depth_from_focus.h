#pragma once
// Depth from focus and the all-in-focus image (docs/focus.md): a sweep of
// the stage's z gives each view a focus stack; per pixel, a local focus
// measure (the squared gradient of the lightly smoothed frame, averaged over
// a window, as shape from focus does with Nayar and Nakagawa's sum-modified
// Laplacian) is that pixel's focus curve, its peak (a Gaussian through the
// best sample and its neighbours) is the z where the pixel is sharpest, i.e.
// the height of what it sees on the stage's z scale, and the sharpest sample
// is the pixel of the all-in-focus image. The stack is consumed frame by
// frame: memory does not grow with it. A surface's height is better taken
// from its whole region's curve (surface_height_um) than from the median of
// its pixels': a pixel of a featureless patch has no peak of its own.
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/focus/focus_io.h"

namespace multiscope::focus {

// One view's frames, CV_8UC1 of one size, at strictly ascending z.
struct FocusStack {
  std::vector<double> z_um;
  std::vector<cv::Mat> frames;
};

struct DepthOptions {
  int window_px = 15;           // the local measure is averaged over this square (odd)
  double smooth_px = 1.0;       // Gaussian smoothing before the gradient (0: none)
  double min_confidence = 0.3;  // below it a pixel gets no height (NaN)
};

struct DepthMap {
  // CV_32F, per pixel: the z of its focus peak, NaN where the confidence is
  // below the minimum or the peak is at either end of the sweep (not bracketed).
  cv::Mat height_um;
  // CV_32F in [0, 1]: 1 - (the curve's lowest value / its peak); 0 = no focus change.
  cv::Mat confidence;
  cv::Mat all_in_focus;  // CV_8U: every pixel from the frame where it is sharpest
};

// InputError for fewer than three frames, frames of other sizes or types,
// z not strictly ascending or an even or non-positive window.
DepthMap depth_from_focus(const FocusStack& stack, const DepthOptions& options = {});

// Captures every camera at each z (strictly ascending; within the stage's
// travel) and returns one stack per camera (raw frames); *time_s, when
// given, gets the time the moves and exposures took.
std::vector<FocusStack> sweep_stacks(FocusIO& io, const std::vector<double>& z_um, const ZMoveOptions& move = {},
                                     double* time_s = nullptr);

// The median height of the region's pixels that have one (NaN if none).
double median_height_um(const DepthMap& map, const cv::Mat& mask);

// The z where a region of the stack is sharpest: the measure over the
// region in every frame, and a least-squares Gaussian through the best
// sample and up to three either side; NaN when the best is the first or the
// last frame (not bracketed). InputError as sharpness() for a bad region.
double surface_height_um(const FocusStack& stack, const Region& region, Measure measure = Measure::tenengrad);

}  // namespace multiscope::focus
