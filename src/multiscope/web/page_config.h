#pragma once
// What the page needs to know of the rig to draw its views: each view's size,
// zoom and scale (for the scale bar), which view is the low- and which the
// high-zoom one, and the outline of every higher-zoom field inside each
// lower-zoom view (the cameras are fixed to one another, so the outlines are
// too; the stage moves the sample under all of them).
#include <nlohmann/json.hpp>

#include "multiscope/rig/rig_config.h"

namespace multiscope::web {

// {rig, views: [{index, and the view's shape of geometry/view_geometry_json.h}],
//  low_zoom_view, high_zoom_view,
//  fields: [{in_view, of_view, name, corners_px: [[x, y] x 4]}]}
nlohmann::json page_config(const rig::RigConfig& rig);

}  // namespace multiscope::web
