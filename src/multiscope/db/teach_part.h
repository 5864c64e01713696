#pragma once
// Teaching a part from one region in ONE view: the region is taken to world
// micrometres through that view's geometry, and track::teach_target maps it
// into every view of the rig and cuts each view's model from its own frame
// (the paper warns that choosing the model image per magnification by hand
// is error-prone). The result is what the parts database stores, and a
// stored part turns back into the tracker's TargetModel.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "multiscope/db/parts_db.h"
#include "multiscope/geometry/view_geometry.h"
#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::db {

// "x,y,w,h": the pixel rectangle of columns x..x+w-1 and rows y..y+h-1;
// "x,y,w,h,angle": that rectangle turned angle degrees counter-clockwise on
// screen about its centre. Pixel centres at integers; fractions allowed.
// Returned as a cv::RotatedRect (whose angle turns clockwise). InputError
// naming the text when it is malformed or has a non-positive side.
cv::RotatedRect parse_roi(const std::string& text);

// A rotated rectangle between one view's pixels and world um.
cv::RotatedRect region_px_to_um(const geometry::ViewGeometry& view, const cv::RotatedRect& region_px);
cv::RotatedRect region_um_to_px(const geometry::ViewGeometry& view, const cv::RotatedRect& region_um);

// Models for every view the world region fits in; frames[i] is view i's
// frame (as the tracker will see it: after the camera's pipeline).
// InputError when the frames do not match the views or no view gets a model.
// `scales`: the scale range the models are made for (kept in each stored
// model file, so the part's models keep their own scale).
TaughtModels teach_from_region_um(const std::string& name, const std::vector<cv::Mat>& frames,
                                  const std::vector<geometry::ViewGeometry>& views, const cv::RotatedRect& region_um,
                                  cv::Size2d size_um, match::ScaleRange scales = {});
// The same from a region in view `view`'s pixels; InputError when the view
// does not exist or the region does not lie inside that view's image.
TaughtModels teach_from_view(const std::string& name, const std::vector<cv::Mat>& frames,
                             const std::vector<geometry::ViewGeometry>& views, int view,
                             const cv::RotatedRect& region_px, cv::Size2d size_um, match::ScaleRange scales = {});

// The tracker's target for a stored part on a rig: each view gets the stored
// model of its magnification (views without one are not searched).
// InputError when the part is untaught or no model fits any view.
track::TargetModel to_target_model(const Part& part, const std::vector<geometry::ViewGeometry>& views);

}  // namespace multiscope::db
