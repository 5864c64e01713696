#pragma once
// Where in each view to measure a tracked target's focus: its body, from
// the tracker's pose (fused world position and angle) and its physical size,
// shrunk so that its outline (where the plate, at another height, shows
// through the blur) is left out. A part's top is then what is measured.
#include <optional>
#include <vector>

#include "multiscope/focus/measures.h"
#include "multiscope/geometry/view_geometry.h"

namespace multiscope::focus {

// Per view, the rectangle length x width (size_um) centred at center_um,
// turned angle_deg counter-clockwise on screen and scaled by `keep` (0..1]
// about its centre, as a mask and its bounding ROI; nothing where no pixel of
// it is in the view. InputError for a non-positive size or keep outside (0, 1].
std::vector<std::optional<Region>> target_regions(const std::vector<geometry::ViewGeometry>& views,
                                                  cv::Point2d center_um, double angle_deg, cv::Size2d size_um,
                                                  double keep = 0.8);

// Pixels the region counts (its mask's, or its ROI's area).
int region_pixels(const Region& r);

}  // namespace multiscope::focus
