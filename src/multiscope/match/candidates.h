#pragma once
// Where the search starts and what it carries on: the exhaustive search of
// the top level (every local maximum of r over position, angle and scale)
// and the rules that keep the candidates worth refining at each level.
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/match/level_search.h"

namespace multiscope::match {

// Every placement of every variant the window allows (`variants`: index
// k + angles * j, in the scan form), scored by placement_scan; candidates are
// the local maxima of r over (x, y, angle, scale) at or above floor_r.
std::vector<Candidate> search_top(const LevelSearch& ls, const std::vector<const TemplateVariant*>& variants,
                                  const cv::Mat& img8, float floor_r);

// Keeps the candidates worth refining: one per pose, those above `thresh`
// and, unless the scene is clearly strong (its max_results-th best well above
// the threshold), the best few below it too: a coarse level ranks weak
// matches poorly, and the global best must survive (weak_quota = false: a
// strong match found at full resolution already set `thresh`). Only a crowd
// of passing candidates is thinned, by `margin` below the max_results-th best.
void prune(std::vector<Candidate>& cs, double thresh, int max_results, double margin, double angle_step,
           double scale_step, bool weak_quota);

}  // namespace multiscope::match
