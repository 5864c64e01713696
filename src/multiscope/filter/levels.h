#pragma once
// Illumination: the frame grabber's black and white references (paper §3.1):
// grey levels <= black map to 0, >= white to 255, linear in between. A camera
// gain and offset is the same mapping; `auto_levels` reads the references off
// the histogram so that views of different brightness come out alike.
#include <opencv2/core.hpp>

#include "multiscope/filter/histogram.h"

namespace multiscope::filter {

struct Levels {
  double black = 0;    // grey level mapped to 0
  double white = 255;  // grey level mapped to 255; must exceed black
};

// out = round(255 (v - black) / (white - black)), halves rounded up, clamped
// to 0..255. Throws InputError when white <= black.
cv::Mat apply_levels(const cv::Mat& grey8, const Levels& levels);

// The 256-entry table apply_levels uses (exposed for tests and the GUI).
cv::Mat levels_table(const Levels& levels);

// out = gain * v + offset as black/white references. Throws for gain <= 0.
Levels levels_from_gain(double gain, double offset);

struct AutoLevelsOptions {
  double low_percent = 1.0;    // this percentile becomes black
  double high_percent = 99.0;  // this one white
};

// Black and white from the histogram's percentiles; a histogram whose two
// percentiles coincide (a flat image) gives the identity {0, 255}.
Levels auto_levels(const Histogram& histogram, const AutoLevelsOptions& options = {});

// Histogram equalisation (cv::equalizeHist).
cv::Mat equalize(const cv::Mat& grey8);

}  // namespace multiscope::filter
