#pragma once
// Whether two convex polygons overlap with positive area: the collision test
// of the simulator's grip and of the assembly plan (jaws against parts).
#include <opencv2/core.hpp>
#include <vector>

namespace multiscope::geometry {

// Separating axes: true when no edge normal of either polygon separates them;
// polygons that only touch (within 1e-6 of an edge's length) do not overlap.
bool convex_overlap(const std::vector<cv::Point2d>& a, const std::vector<cv::Point2d>& b);

}  // namespace multiscope::geometry
