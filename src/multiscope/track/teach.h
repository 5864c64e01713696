#pragma once
// Teaching a target from one region in world micrometres: the region is
// mapped through the rig geometry into every view and cut from that view's
// own frame, so each magnification gets its model without the error-prone
// hand selection the paper warns about.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "multiscope/geometry/view_geometry.h"
#include "multiscope/match/scale_range.h"
#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::track {

// `region_um`: a rotated rectangle in world um (cv::RotatedRect, whose angle
// turns clockwise on screen) around the object; only pixels inside it make
// the model (a mask), so the surroundings do not count when it is found. Views where the mapped region
// does not fit inside the frame, or covers fewer than min_side_px on a side,
// get no model. Throws InputError when no view gets one. `exclude_um`: parts
// of the region that are not the object (the gap between a gripper's jaws,
// where the plate moves), left out of the mask. `scales`: the scale range the
// models are made for (docs/match.md), for a rig whose zoom may be turned.
TargetModel teach_target(const std::string& name, const std::vector<cv::Mat>& frames,
                         const std::vector<geometry::ViewGeometry>& views, const cv::RotatedRect& region_um,
                         cv::Size2d size_um, int min_side_px = 12, const std::vector<cv::RotatedRect>& exclude_um = {},
                         match::ScaleRange scales = {});

}  // namespace multiscope::track
