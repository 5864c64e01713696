#pragma once
// One pyramid level of a search: the level's image as the kernel reads it,
// which keys (integer centres), angles and scales the search may use there,
// the kernel's score of one placement, and the hill climb that refines a
// candidate predicted from the coarser level.
#include <cstdint>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/match/corr_kernel.h"
#include "multiscope/match/ncc_model.h"

namespace multiscope::match {

constexpr double kInvalid = -2.0;

// An image level as the kernel reads it. The kernel reads whole 16-pixel
// chunks past a template's last column (multiplied by zero coefficients);
// `limit` is the end of memory that may be read, and placements whose reads
// would pass it are copied to a zero-padded scratch first.
struct LevelImage {
  cv::Mat mat;
  const uint8_t* limit = nullptr;
  int w = 0, h = 0;
};

struct Candidate {
  int kx = 0, ky = 0;  // integer centre key: centre = key + the level's fractional centre
  int k = -1;          // angle index at its level; -1 = made on demand
  int j = 0;           // scale index at its level (on demand: -1)
  double angle = 0;    // the variant's angle, degrees
  double scale = 1.0;  // the variant's scale
  double r = kInvalid;
  double sx = 0, sy = 0, sa = 0, ss = 0;  // sub-pixel offsets: px, px, angle steps, scale steps
  bool predicted = false;                 // pose predicted from the coarser level, not climbed here
};

// Vertex of the parabola through (-1, a), (0, b), (1, c), within half a step.
double parabola_peak(double a, double b, double c);

// The angles and scales a search may use: the search ranges, with half a
// level step of slack at coarse levels so that their ends are reachable.
struct SearchWindow {
  AngleRange angles;
  ScaleRange scales;
  bool angle_in(double a, double tol) const;
  double clamp_angle(double a) const;
  bool scale_in(double s, double log_tol) const;
  double clamp_scale(double s) const { return std::clamp(s, scales.min, scales.max); }
};

// The variant of angle index k and scale index j (k = -1: the candidate's own,
// made on demand); nullptr when it cannot be made.
using VariantFn = std::function<const TemplateVariant*(int k, int j)>;

class LevelSearch {
 public:
  LevelSearch(const ModelLevel& ml, const LevelImage& img, cv::Rect2d centre_box, bool exact_region,
              const SearchWindow& win, CorrSumsFn fn);

  double frac_x() const { return frac_x_; }
  double frac_y() const { return frac_y_; }
  int angles() const { return int(ok_.size()); }
  int scales() const { return int(scale_ok_.size()); }
  bool angle_ok(int k) const { return ok_[size_t(k)]; }
  bool scale_ok(int j) const { return scale_ok_[size_t(j)]; }
  const ModelLevel& level() const { return ml_; }

  // True when the region admits a centre at this key (the test is one per axis).
  bool centre_allowed(int kx, int ky) const { return x_allowed(kx) && y_allowed(ky); }
  bool x_allowed(int kx) const;
  bool y_allowed(int ky) const;
  // r of variant v centred at the key; kInvalid off the image or the region.
  double eval(const TemplateVariant& v, int kx, int ky) const;
  // The kernel's sums for variant v with its box's top-left at (x, y).
  CorrSums sums(const TemplateVariant& v, int x, int y) const;
  // The nearest key whose centre the region allows.
  void clamp_key(int& kx, int& ky) const;
  // Key range where variant v fits the image and the region, as [lo, hi] per axis.
  void key_range(const TemplateVariant& v, int& x0, int& x1, int& y0, int& y1) const;

  int wrap_k(int k) const;
  bool valid_k(int k) const { return k >= 0 && k < angles() && ok_[size_t(k)]; }
  bool valid_j(int j) const { return j >= 0 && j < scales() && scale_ok_[size_t(j)]; }

 private:
  const ModelLevel& ml_;
  const LevelImage& img_;
  cv::Rect2d box_;
  bool exact_;
  CorrSumsFn fn_;
  double frac_x_ = 0, frac_y_ = 0;
  std::vector<char> ok_, scale_ok_;
  mutable std::vector<uint8_t> scratch_;
};

// Hill-climbs from a predicted pose: 3x3 positions, then the neighbouring
// angles, then the neighbouring scales, until none moves; then parabolic
// sub-step offsets on every axis.
Candidate climb(const LevelSearch& ls, const VariantFn& variant, Candidate c);

// The climb with the model turned and scaled to the candidate's own pose
// (levels that keep no variant for it: level 0 of a wide range).
Candidate climb_on_demand(const LevelSearch& ls, Candidate c);

// The level's variants through its cache, held for as long as this lives
// (a variant over the cache's budget is made once per search, not per use).
class LevelVariants {
 public:
  explicit LevelVariants(const ModelLevel& ml) : ml_(ml), held_(size_t(ml.angle_count() * ml.scale_count())) {}
  const TemplateVariant* operator()(int k, int j);
  VariantFn fn() {
    return [this](int k, int j) { return (*this)(k, j); };
  }

 private:
  const ModelLevel& ml_;
  std::vector<std::shared_ptr<const TemplateVariant>> held_;
};

}  // namespace multiscope::match
