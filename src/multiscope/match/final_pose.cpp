#include "multiscope/match/final_pose.h"

#include <algorithm>
#include <cmath>

namespace multiscope::match {

namespace {
// Half a pixel cell, a hair less so that rounding keeps the placement.
constexpr double kCellHalf = 0.4999;
}  // namespace

FinalPose::FinalPose(const NccModel& model, int top, const cv::Mat& work, const LevelSearch& ls0,
                     const SearchWindow& win, cv::Rect region, bool subpixel)
    : model_(model), work_(work), ls0_(ls0), win_(win), region_(region), subpixel_(subpixel) {
  const ModelLevel& l0 = model.level(0);
  single_angle_ = win.angles.min_deg == win.angles.max_deg;
  single_scale_ = win.scales.single();
  frac_x_ = l0.center_x - std::floor(l0.center_x);
  frac_y_ = l0.center_y - std::floor(l0.center_y);
  // A prediction from the level above may be off by about one of its steps.
  const ModelLevel& l1 = model.level(top >= 1 ? 1 : 0);
  max_turn_deg_ = std::max(2.0 * l0.angle_step_deg, l1.angle_step_deg);
  max_log_scale_ = std::max(2.0 * l0.scale_step, l1.scale_step);
  if (l0.angle_count() == 1 && l0.scale_count() == 1 && !l0.on_demand) {
    exact0_holder_ = l0.variant(0, 0);
    if (exact0_holder_->exact) exact0_ = exact0_holder_.get();
  }
}

std::optional<Pose> FinalPose::refine_from(const Pose& start, double max_shift_px, const Pose& cell, bool keep_cell,
                                           double give_up_r, bool& gave_up) const {
  const RefineMotion mo{!single_angle_, !single_scale_, max_shift_px, max_turn_deg_, max_log_scale_, give_up_r};
  auto q = model_.refiner().refine(work_, start, mo, &gave_up);
  // A climbed pose is the best of its pixel cell's neighbours: the refined
  // optimum belongs in that cell (it leaves it only across a near-tie), so
  // it is kept there and r stays that of the best placement.
  if (q && keep_cell) {
    if (std::abs(q->x - cell.x) > 1.0 || std::abs(q->y - cell.y) > 1.0) return std::nullopt;
    q->x = std::clamp(q->x, cell.x - kCellHalf, cell.x + kCellHalf);
    q->y = std::clamp(q->y, cell.y - kCellHalf, cell.y + kCellHalf);
  }
  return q;
}

std::optional<Pose> FinalPose::refine(const Candidate& c, bool fallback, double give_up_r) const {
  const ModelLevel& l0 = model_.level(0);
  Pose p{c.kx + frac_x_ + c.sx, c.ky + frac_y_ + c.sy, c.angle, c.scale};
  if (c.k >= 0 && !single_angle_) p.angle_deg = c.angle + c.sa * l0.angle_step_deg;
  if (c.k >= 0 && !single_scale_) p.scale = c.scale * std::exp(c.ss * l0.scale_step);
  if (single_scale_) p.scale = win_.scales.min;
  const Pose grid{c.kx + frac_x_, c.ky + frac_y_, p.angle_deg, p.scale};
  bool gave_up = false;
  if (auto q = refine_from(p, c.predicted ? 2.5 : 1.5, grid, !c.predicted, give_up_r, gave_up)) {
    p = *q;
  } else if (gave_up) {
    return std::nullopt;
  } else if (c.predicted && fallback) {
    // The refiner did not converge from the prediction: the discrete climb
    // with the model turned to the predicted pose, then the refiner again.
    Candidate at = c;
    at.scale = p.scale;
    const Candidate d = climb_on_demand(ls0_, at);
    p = Pose{d.kx + frac_x_ + d.sx, d.ky + frac_y_ + d.sy, d.angle, d.scale};
    if (auto q2 = refine_from(p, 1.5, Pose{d.kx + frac_x_, d.ky + frac_y_, 0, 1}, true, give_up_r, gave_up)) p = *q2;
    if (gave_up) return std::nullopt;
  }
  // The region bounds the reported centre: the pixel containing it.
  const double rx0 = region_.x - 0.5, ry0 = region_.y - 0.5;
  p.x = std::clamp(p.x, rx0, rx0 + region_.width - 1e-6);
  p.y = std::clamp(p.y, ry0, ry0 + region_.height - 1e-6);
  return p;
}

std::optional<double> FinalPose::exact_r(const Pose& p) const {
  if (exact0_ && wrap_deg(exact0_->angle_deg) == wrap_deg(p.angle_deg) && exact0_->scale == p.scale) {
    // The unresampled model: the kernel's integer sums are eq. 3.4 exactly.
    const int left = std::clamp(int(std::lround(p.x - exact0_->center_x)), 0, work_.cols - exact0_->width);
    const int top = std::clamp(int(std::lround(p.y - exact0_->center_y)), 0, work_.rows - exact0_->height);
    return exact0_->ncc(ls0_.sums(*exact0_, left, top));
  }
  if (const auto r = model_.scorer().ncc(p.angle_deg, work_, p.x, p.y, p.scale)) return r;
  // Near the image's edge: the turned model clamped inside it.
  const ModelLevel& l0 = model_.level(0);
  const RotatedModel rm = rotate_model(l0.values, l0.mask, l0.center_x, l0.center_y, p.angle_deg, p.scale);
  if (rm.values.empty() || rm.values.cols > work_.cols || rm.values.rows > work_.rows) return std::nullopt;
  const int left = std::clamp(int(std::lround(p.x - rm.center_x)), 0, work_.cols - rm.values.cols);
  const int top = std::clamp(int(std::lround(p.y - rm.center_y)), 0, work_.rows - rm.values.rows);
  return exact_ncc(rm, work_, left, top);
}

std::optional<Match> FinalPose::finish(const Candidate& c, bool fallback, double give_up_r) const {
  std::optional<Pose> refined =
      subpixel_ ? refine(c, fallback, give_up_r) : Pose{c.kx + frac_x_, c.ky + frac_y_, c.angle, c.scale};
  if (!refined) return std::nullopt;
  Pose p = *refined;
  p.angle_deg = wrap_deg(win_.clamp_angle(p.angle_deg));
  if (single_angle_) p.angle_deg = win_.angles.min_deg;
  p.scale = single_scale_ ? win_.scales.min : win_.clamp_scale(p.scale);
  const auto r = exact_r(p);
  if (!r) return std::nullopt;
  Match m;
  m.x = p.x, m.y = p.y, m.angle_deg = p.angle_deg, m.scale = p.scale, m.r = *r;
  m.score = std::max(m.r, 0.0) * std::max(m.r, 0.0) * 100.0;
  return m;
}

}  // namespace multiscope::match
