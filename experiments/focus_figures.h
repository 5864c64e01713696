#pragma once
// The focus experiment's pictures: the height map colour-coded with a scale
// bar, and the all-in-focus image beside one frame of the sweep.
#include <opencv2/core.hpp>
#include <string>

#include "multiscope/focus/depth_from_focus.h"

namespace multiscope::experiments {

// BGR: heights lo_um .. hi_um on a colour scale (viridis), pixels without a
// height dark grey, a labelled scale bar on the right.
cv::Mat height_map_picture(const focus::DepthMap& map, double lo_um, double hi_um, const std::string& title);

// BGR: the all-in-focus image and a single frame side by side, labelled.
cv::Mat all_in_focus_picture(const cv::Mat& all_in_focus, const cv::Mat& frame, const std::string& frame_label);

// Writes a PNG; InputError naming the path when it cannot (the --out folder).
void write_png(const std::string& path, const cv::Mat& image);

}  // namespace multiscope::experiments
