#pragma once
// Non-maximum suppression of matches on their rotated boxes.
#include <vector>

namespace multiscope::match {

struct Match;

// Area of the intersection of two rotated w x h boxes, as a share of one box
// (both have the model's size): 0 = apart, 1 = the same box.
double box_overlap(double x1, double y1, double a1_deg, double x2, double y2, double a2_deg, double w, double h);

// Sorts by score (best first) and drops any match whose box overlaps a better
// kept one by more than max_overlap; keeps at most max_results.
std::vector<Match> suppress_overlaps(std::vector<Match> matches, double w, double h, double max_overlap,
                                     int max_results);

}  // namespace multiscope::match
