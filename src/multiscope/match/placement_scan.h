#pragma once
// Scores every placement of a template variant over a block of positions at
// once: the form of the search that suits the small top-level templates,
// where per-placement calls would cost more than the arithmetic. The dot
// products sweep positions with one broadcast coefficient per support pixel;
// the image sums come from exact integer row prefix sums over the support's
// runs.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/match/template_variant.h"

namespace multiscope::match {

struct ScanImage {
  int w = 0, h = 0;
  cv::Mat values;                // CV_32F copy of the image
  std::vector<int32_t> sum, sq;  // per row: prefix sums of I and I^2, (w + 1) per row
};

ScanImage make_scan_image(const cv::Mat& img8);

// r (eq. 3.4) for the variant's box top-left at every (x, y) with
// x0 <= x <= x1, y0 <= y <= y1 (all inside the image); out is row-major,
// (x1 - x0 + 1) per row. Flat patches give 0.
void scan_placements(const ScanImage& img, const TemplateVariant& v, int x0, int x1, int y0, int y1, float* out);

}  // namespace multiscope::match
