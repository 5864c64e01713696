#pragma once
// The search proper over one image: the crop the region can reach and its
// box pyramid (Frame); the exhaustive top level; the best candidates followed
// to full resolution first, so that a strong match found there raises the bar
// the others must clear at every level; the rest carried down level by level
// and finished at full resolution.
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/match/level_search.h"
#include "multiscope/match/ncc_search.h"

namespace multiscope::match {

struct Frame {
  cv::Rect region, crop;  // image coordinates
  cv::Mat work;           // image(crop)
  std::vector<cv::Mat> pyr;
  std::vector<LevelImage> levels;
  int top = 0;

  cv::Rect region_in_work() const { return region - crop.tl(); }
  // Continuous centre interval of the region at level l (work coordinates).
  cv::Rect2d centre_box(int l) const;
};

// `region`: where centres may lie (image coordinates, already checked).
Frame make_frame(const NccModel& model, const cv::Mat& image, const SearchOptions& options, const cv::Rect& region);

// The matches that pass the minimum score, in image coordinates, before
// overlap suppression.
std::vector<Match> pyramid_search(const NccModel& model, const Frame& frame, const SearchOptions& options,
                                  SearchStats* stats);

}  // namespace multiscope::match
