#pragma once
// Hierarchical NCC search (paper §3.2): exhaustive at the top pyramid level
// over every rotated (and scaled) variant, then each candidate is refined
// level by level down to full resolution, where the pose is refined sub-pixel
// and scored.
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "multiscope/match/ncc_model.h"

namespace multiscope::match {

struct SearchOptions {
  AngleRange angles;        // must lie within the model's range
  ScaleRange scales;        // likewise (1:1 = the model as taught)
  double min_score = 50.0;  // percent of eq. 3.5
  int max_results = 1;
  double max_overlap = 0.5;        // of the smaller rotated box, 0..1
  std::optional<cv::Rect> region;  // where the model centre may lie (image px)
  int top_level = -1;              // -1 = the model's
  bool subpixel = true;
};

// One instance, best first. (x, y) is the model centre ((w-1)/2, (h-1)/2 in
// model pixels) in the image, pixel centres at integers; the angle is
// counter-clockwise on screen; the scale is the model's size in the image
// over its taught size (1 when scale is not searched); r is eq. 3.4 at full
// resolution for the model turned to `angle_deg` and scaled by `scale` at the
// nearest pixel placement; score = max(r,0)^2*100.
struct Match {
  double x = 0, y = 0;
  double angle_deg = 0;
  double score = 0;
  double r = 0;
  double scale = 1.0;
};

// What one search did: its top level and how many candidates each level
// refined (index = level; level 0: the candidates scored at full resolution).
// For tuning and benchmark notes; a search does not need it.
struct SearchStats {
  int top_level = 0;
  std::vector<int> candidates;
  int probed = 0;  // candidates followed to full resolution first, to bound the rest
};

// Throws InputError on a bad image (empty, model larger than it), bad options
// (score outside 0..100, max results < 1, overlap outside 0..1, a region
// outside the image or admitting no placement of the model, angles or scales
// the model was not made for, a top level coarser than the model's).
std::vector<Match> find_matches(const NccModel& model, const cv::Mat& image, const SearchOptions& options = {},
                                SearchStats* stats = nullptr);

// True when some centre pixel of `region` (in an image of `image_size`) has
// the model, at some angle and scale of the options, wholly inside the image:
// what find_matches() requires of a region.
bool region_admits_placement(const NccModel& model, cv::Size image_size, const cv::Rect& region,
                             const SearchOptions& options);

}  // namespace multiscope::match
