#pragma once
// Hierarchical NCC search (paper §3.2): exhaustive at the top pyramid level
// over every rotated variant, then each candidate is refined level by level
// down to full resolution, where the pose is refined sub-pixel and scored.
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "multiscope/match/ncc_model.h"

namespace multiscope::match {

struct SearchOptions {
  AngleRange angles;        // must lie within the model's range
  double min_score = 50.0;  // percent of eq. 3.5
  int max_results = 1;
  double max_overlap = 0.5;        // of the smaller rotated box, 0..1
  std::optional<cv::Rect> region;  // where the model centre may lie (image px)
  int top_level = -1;              // -1 = the model's
  bool subpixel = true;
};

// One instance, best first. (x, y) is the model centre ((w-1)/2, (h-1)/2 in
// model pixels) in the image, pixel centres at integers; the angle is
// counter-clockwise on screen; r is eq. 3.4 at full resolution for the model
// rotated to `angle_deg` at the nearest pixel placement; score = max(r,0)^2*100.
struct Match {
  double x = 0, y = 0;
  double angle_deg = 0;
  double score = 0;
  double r = 0;
};

// Throws InputError on a bad image (empty, model larger than it), bad options
// (score outside 0..100, max results < 1, overlap outside 0..1, a region
// outside the image, angles the model was not made for, a top level coarser
// than the model's).
std::vector<Match> find_matches(const NccModel& model, const cv::Mat& image, const SearchOptions& options = {});

}  // namespace multiscope::match
