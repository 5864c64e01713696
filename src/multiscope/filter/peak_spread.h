#pragma once
// Periodic noise is the camera's: a grating lies over the whole frame with
// one amplitude and phase. An object's own periodic detail (an IC's leads at
// their pitch, its marking's strokes) lies only where the object is, and
// once the object is in focus its harmonics stand out of the spectrum as
// sharply as a grating's. Notching them takes detail out of the object (the
// demo IC's high-zoom score fell from 98 to 87 at some angles). What tells
// the two apart is where the peak's power is: this measures, per peak, how
// evenly it is spread over the frame.
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/filter/peaks.h"

namespace multiscope::filter {

// The frame is cut into tiles_x x tiles_y tiles; in each, the peak's
// frequency is demodulated (mean removed, a Hann window on the tile, phases
// in frame coordinates, so a grating gives every tile the same phasor). The
// spread is the mean phasor of the weaker half of the tiles, along the mean
// phasor of all of them, over the latter's length: near 1 for a grating (a
// weaker tile differs by the texture's scatter only), near 0 (or below) for
// detail confined to fewer than half of the tiles. On the realistic rig's
// high zoom: its gratings 0.84-0.98, a focused IC's peaks -0.8-0.37.
// Tiles under 8 px a side make no estimate: the spread is then 1.
struct SpreadOptions {
  int tiles_x = 4, tiles_y = 4;
};
double peak_spread(const cv::Mat& grey8, const SpectralPeak& peak, const SpreadOptions& options = {});

// The peaks whose spread is at least min_spread, in their order.
std::vector<SpectralPeak> spread_peaks(const cv::Mat& grey8, const std::vector<SpectralPeak>& peaks, double min_spread,
                                       const SpreadOptions& options = {});

}  // namespace multiscope::filter
