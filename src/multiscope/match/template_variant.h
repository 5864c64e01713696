#pragma once
// A model (or one pyramid level of it) rotated to one angle, in the two forms
// the matcher needs: float values for exact scoring, and quantised int16 rows
// for the SIMD kernel.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/match/corr_kernel.h"

namespace multiscope::match {

// The model resampled at an angle. Values come from valid model pixels only
// (normalised bilinear: masked-out pixels and the corners a rotation brings in
// never count); `valid` marks the support.
struct RotatedModel {
  cv::Mat values;                     // CV_32F, box-sized
  cv::Mat valid;                      // CV_8U, 255 = support
  double center_x = 0, center_y = 0;  // the model centre in box coordinates
};

// The box a model turned by angle_deg and scaled by `scale` (about its centre)
// is resampled into: the model centre at (cx, cy) of the box (the model's
// fractional centre kept), its size, and the inverse map box -> model,
// d = inv * (x, y, 1).
struct RotationBox {
  double cx = 0, cy = 0;
  int width = 0, height = 0;
  cv::Matx23d inv;
};
RotationBox rotation_box(int model_w, int model_h, double cx, double cy, double angle_deg, double scale = 1.0);

// values32f/mask8 are the model (at some pyramid level); (cx, cy) its centre.
// The angle is in degrees, counter-clockwise on screen (cv::getRotationMatrix2D);
// the scale is about the centre. Angle 0 at scale 1 is an exact copy. The box
// is trimmed to the support, and the fractional part of the centre is kept,
// so positions map between variants by integer offsets.
RotatedModel rotate_model(const cv::Mat& values32f, const cv::Mat& mask8, double cx, double cy, double angle_deg,
                          double scale = 1.0);

// One support pixel of a variant, for kernels that sweep positions.
struct TemplateTap {
  int dx, dy;
  float coef;
};
// A run of support pixels in one row: x in [x0, x1).
struct TemplateRun {
  int dy, x0, x1;
};

// The kernel form of a RotatedModel.
struct TemplateVariant {
  double angle_deg = 0;
  double scale = 1.0;
  int width = 0, height = 0;  // box size in pixels
  int stride = 0;             // int16 per row, a multiple of 16
  double center_x = 0, center_y = 0;
  std::vector<int16_t> coef;      // (value - mean) * scale on the support, 0 elsewhere
  std::vector<int16_t> mask;      // -1 on the support, 0 elsewhere
  int64_t count = 0;              // support pixels
  int64_t coef_sum = 0;           // sum of coef (not exactly 0 after rounding)
  double coef_var = 0;            // count * sum coef^2 - coef_sum^2
  bool exact = false;             // coef are the model's grey levels: ncc() is eq. 3.4 exactly
  std::vector<TemplateTap> taps;  // the non-zero coefficients (placement_scan's form; may be left out)
  std::vector<TemplateRun> runs;  // the support, row by row (likewise)

  // Normalised correlation r (eq. 3.4) from the kernel's sums; 0 on a flat patch.
  double ncc(const CorrSums& s) const {
    const double n = double(count);
    const double d = n * double(s.sum_sq) - double(s.sum) * double(s.sum);
    if (d <= 0.0 || coef_var <= 0.0) return 0.0;
    const double num = n * double(s.dot) - double(coef_sum) * double(s.sum);
    return std::clamp(num / (std::sqrt(coef_var) * std::sqrt(d)), -1.0, 1.0);
  }
};

// with_scan_form = false leaves out taps and runs: only the exhaustive top
// level sweeps positions; the climbs below use the kernel form alone.
TemplateVariant make_variant(const RotatedModel& rm, double angle_deg, double scale = 1.0, bool with_scan_form = true);

// Approximate bytes a variant holds (for the model's cache budget).
size_t variant_bytes(const TemplateVariant& v);

// Exact (double precision) normalised correlation of a rotated model placed
// with its box's top-left at (left, top) of img8; 0 on a flat patch. The box
// must lie inside the image.
double exact_ncc(const RotatedModel& rm, const cv::Mat& img8, int left, int top);

}  // namespace multiscope::match
