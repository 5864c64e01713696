#pragma once
// Calibration from stage moves: measure each view's pixel <-> stage-um affine
// instead of assuming it. The stage visits known positions; a textured patch
// is matched in every view at every position; per view a 2x3 affine
// px = M * stage + c is fitted (RANSAC, then least squares on the inliers).
// M is the view's linear part; the offsets c fix where the world origin lands
// once the reference view's centre is declared the origin (only relative
// offsets are observable).
#include <functional>
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/rig/rig_config.h"

namespace multiscope::rig {

struct StagePoint {
  cv::Point2d stage_um;
  cv::Point2d px;
};

struct AffineFit {
  cv::Matx23d px_from_stage = cv::Matx23d::zeros();
  double rms_px = 0;  // residual of the inliers
  double rms_um = 0;  // the same, in stage micrometres
  int inliers = 0;
  int samples = 0;
};

// Least-squares affine with outliers rejected (residual above outlier_px).
// Throws InputError with fewer than 3 usable points or a degenerate layout.
AffineFit fit_stage_affine(const std::vector<StagePoint>& points, double outlier_px = 0.5);

// View geometries from per-view fits: linear parts as measured; the world
// origin is the centre of the reference view's image.
std::vector<geometry::ViewGeometry> views_from_fits(const std::vector<AffineFit>& fits,
                                                    const std::vector<geometry::ViewGeometry>& nominal, int reference);

struct CalibrationPlan {
  std::vector<cv::Point2d> stage_um;  // the first is where the patches are cut
  int patch_px = 128;                 // side of the matched patch in every view
  int frames_per_position = 4;        // exposures averaged at each position
  int grid = 5;                       // default_plan: grid x grid positions (odd)
  bool flat_field = true;             // divide out each view's smooth gain (vignetting), estimated from the sequence
};

// A grid (5x5 by default) centred on the stage origin, as wide as keeps the patch inside
// the reference (highest-zoom) view with a margin.
CalibrationPlan default_plan(const RigConfig& rig, int grid = 5, int frames_per_position = 4);

// One image per camera with the stage at the given position (already through
// the camera's filter pipeline).
using CaptureFn = std::function<std::vector<cv::Mat>(cv::Point2d stage_um)>;

struct ViewCalibration {
  geometry::ViewGeometry geometry;  // measured
  AffineFit fit;
  std::vector<StagePoint> points;
};

// Runs the plan: cuts the most textured patch near each view's centre at the
// first position, finds it at every position, fits, and returns the measured
// geometry per camera. Throws InputError when a view has no texture to match
// or too few positions were matched.
std::vector<ViewCalibration> calibrate_views(const RigConfig& rig, const CaptureFn& capture,
                                             const CalibrationPlan& plan);

}  // namespace multiscope::rig
