#pragma once
// Paints one object into a view's radiance image: each layer's exact pixel
// coverage is composited ("over") into a premultiplied patch the size of its
// layers' bounding box; the patch is blurred for defocus (blurring colour
// and coverage together is what a defocused object in front of the plate
// looks like: its edge spreads over the plate); then the patch goes over the
// image. Consecutive layers blurred alike share one patch, so an object
// whose surfaces are all equally sharp costs one patch; a surface at another
// height (an IC's leads under its top) gets its own, painted before the ones
// above it. Work is proportional to the object's size in the view.
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/sim/coverage.h"
#include "multiscope/sim/shapes.h"

namespace multiscope::sim {

// px_from_local maps the shape's um to this view's pixels; blur_sigma_px has
// one defocus blur per surface of the shape. scratch is reused between calls
// to save allocations.
void draw_object(const ObjectShape& shape, const cv::Matx23d& px_from_local, const std::vector<double>& blur_sigma_px,
                 cv::Mat& radiance32f, CoverageRaster& scratch);

}  // namespace multiscope::sim
