#include "multiscope/match/level_search.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace multiscope::match {

namespace {
constexpr int kMaxClimbSteps = 8;
}  // namespace

double parabola_peak(double a, double b, double c) {
  const double den = a - 2 * b + c;
  if (!(den < 0) || a <= kInvalid || c <= kInvalid) return 0.0;
  return std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
}

bool SearchWindow::angle_in(double a, double tol) const {
  if (angles.full_circle()) return true;
  double d = std::fmod(a - angles.min_deg + tol, 360.0);
  if (d < 0) d += 360.0;
  return d <= (angles.max_deg - angles.min_deg) + 2 * tol + 1e-9;
}

double SearchWindow::clamp_angle(double a) const {
  if (angle_in(a, 0)) return angles.max_deg - angles.min_deg == 0 ? angles.min_deg : a;
  auto dist = [](double x, double y) { return std::abs(wrap_deg(x - y)); };
  return dist(a, angles.min_deg) <= dist(a, angles.max_deg) ? angles.min_deg : angles.max_deg;
}

bool SearchWindow::scale_in(double s, double log_tol) const {
  const double l = std::log(s);
  return l >= std::log(scales.min) - log_tol - 1e-9 && l <= std::log(scales.max) + log_tol + 1e-9;
}

LevelSearch::LevelSearch(const ModelLevel& ml, const LevelImage& img, cv::Rect2d centre_box, bool exact_region,
                         const SearchWindow& win, CorrSumsFn fn)
    : ml_(ml), img_(img), box_(centre_box), exact_(exact_region), fn_(fn) {
  frac_x_ = ml.center_x - std::floor(ml.center_x);
  frac_y_ = ml.center_y - std::floor(ml.center_y);
  ok_.resize(ml.angles_deg.size());
  for (size_t k = 0; k < ok_.size(); ++k)
    ok_[k] = win.angle_in(ml.angles_deg[k], ml.level == 0 ? 1e-9 : ml.angle_step_deg / 2);
  // Scales sit at the centres of their steps, so even level 0 allows half a
  // step: the final pose's scale is refined and kept inside the window.
  scale_ok_.resize(ml.scales.size());
  for (size_t j = 0; j < scale_ok_.size(); ++j) scale_ok_[j] = win.scale_in(ml.scales[j], ml.scale_step / 2);
}

bool LevelSearch::x_allowed(int kx) const {
  const double cx = kx + frac_x_;
  if (exact_) {
    const double px = std::floor(cx + 0.5);
    return px >= box_.x && px < box_.x + box_.width;
  }
  return cx >= box_.x - 1 && cx <= box_.x + box_.width + 1;
}

bool LevelSearch::y_allowed(int ky) const {
  const double cy = ky + frac_y_;
  if (exact_) {
    const double py = std::floor(cy + 0.5);
    return py >= box_.y && py < box_.y + box_.height;
  }
  return cy >= box_.y - 1 && cy <= box_.y + box_.height + 1;
}

double LevelSearch::eval(const TemplateVariant& v, int kx, int ky) const {
  const int x = kx - int(std::floor(v.center_x)), y = ky - int(std::floor(v.center_y));
  if (x < 0 || y < 0 || x + v.width > img_.w || y + v.height > img_.h) return kInvalid;
  if (!centre_allowed(kx, ky)) return kInvalid;
  return v.ncc(sums(v, x, y));
}

CorrSums LevelSearch::sums(const TemplateVariant& v, int x, int y) const {
  const std::ptrdiff_t step = std::ptrdiff_t(img_.mat.step[0]);
  const uint8_t* p = img_.mat.ptr<uint8_t>(y) + x;
  if (p + (v.height - 1) * step + v.stride <= img_.limit)
    return fn_(v.coef.data(), v.mask.data(), v.stride, v.height, p, step);
  scratch_.assign(size_t(v.height) * v.stride, 0);
  const int cols = std::min(v.stride, img_.w - x);
  for (int r = 0; r < v.height; ++r) std::memcpy(&scratch_[size_t(r) * v.stride], p + r * step, size_t(cols));
  return fn_(v.coef.data(), v.mask.data(), v.stride, v.height, scratch_.data(), v.stride);
}

void LevelSearch::clamp_key(int& kx, int& ky) const {
  int x0, x1, y0, y1;
  if (exact_) {
    x0 = int(std::ceil(box_.x - frac_x_ - 0.5)), x1 = int(std::ceil(box_.x + box_.width - frac_x_ - 0.5)) - 1;
    y0 = int(std::ceil(box_.y - frac_y_ - 0.5)), y1 = int(std::ceil(box_.y + box_.height - frac_y_ - 0.5)) - 1;
  } else {
    x0 = int(std::ceil(box_.x - 1 - frac_x_)), x1 = int(std::floor(box_.x + box_.width + 1 - frac_x_));
    y0 = int(std::ceil(box_.y - 1 - frac_y_)), y1 = int(std::floor(box_.y + box_.height + 1 - frac_y_));
  }
  if (x0 <= x1) kx = std::clamp(kx, x0, x1);
  if (y0 <= y1) ky = std::clamp(ky, y0, y1);
}

void LevelSearch::key_range(const TemplateVariant& v, int& x0, int& x1, int& y0, int& y1) const {
  const int fx = int(std::floor(v.center_x)), fy = int(std::floor(v.center_y));
  x0 = fx, x1 = img_.w - v.width + fx;
  y0 = fy, y1 = img_.h - v.height + fy;
  x0 = std::max(x0, int(std::floor(box_.x - 1 - frac_x_)));
  x1 = std::min(x1, int(std::ceil(box_.x + box_.width + 1 - frac_x_)));
  y0 = std::max(y0, int(std::floor(box_.y - 1 - frac_y_)));
  y1 = std::min(y1, int(std::ceil(box_.y + box_.height + 1 - frac_y_)));
}

int LevelSearch::wrap_k(int k) const {
  const int n = angles();
  if (ml_.wraps) return ((k % n) + n) % n;
  return k;
}

namespace {

// A climb visits a few dozen poses: a flat list beats a hash map here.
class ClimbMemo {
 public:
  ClimbMemo(const LevelSearch& ls, const VariantFn& variant) : ls_(ls), variant_(variant) { memo_.reserve(64); }
  double operator()(int k, int j, int kx, int ky) {
    for (const Seen& m : memo_)
      if (m.k == k && m.j == j && m.kx == kx && m.ky == ky) return m.r;
    const TemplateVariant* v = variant_(k, j);
    const double r = v ? ls_.eval(*v, kx, ky) : kInvalid;
    memo_.push_back({k, j, kx, ky, r});
    return r;
  }

 private:
  struct Seen {
    int k, j, kx, ky;
    double r;
  };
  const LevelSearch& ls_;
  const VariantFn& variant_;
  std::vector<Seen> memo_;
};

// One move of the climb along the angle (axis 0) or scale (axis 1)
// neighbours; true when it moved.
bool climb_axis(const LevelSearch& ls, ClimbMemo& score, Candidate& c, int axis) {
  int best_i = axis == 0 ? c.k : c.j;
  double best = c.r;
  for (int d : {-1, 1}) {
    const int i = axis == 0 ? ls.wrap_k(c.k + d) : c.j + d;
    if (axis == 0 ? (!ls.valid_k(i) || i == c.k) : !ls.valid_j(i)) continue;
    const double r = axis == 0 ? score(i, c.j, c.kx, c.ky) : score(c.k, i, c.kx, c.ky);
    if (r > best) best = r, best_i = i;
  }
  if (best_i == (axis == 0 ? c.k : c.j)) return false;
  (axis == 0 ? c.k : c.j) = best_i;
  c.r = best;
  return true;
}

// Parabolic sub-step offsets about the climbed pose, on every axis searched.
void sub_steps(const LevelSearch& ls, ClimbMemo& score, Candidate& c, bool angles, bool scales) {
  c.sx = parabola_peak(score(c.k, c.j, c.kx - 1, c.ky), c.r, score(c.k, c.j, c.kx + 1, c.ky));
  c.sy = parabola_peak(score(c.k, c.j, c.kx, c.ky - 1), c.r, score(c.k, c.j, c.kx, c.ky + 1));
  c.sa = 0, c.ss = 0;
  if (angles) {
    const int kp = ls.wrap_k(c.k - 1), kn = ls.wrap_k(c.k + 1);
    if (ls.valid_k(kp) && ls.valid_k(kn) && kp != c.k && kn != c.k)
      c.sa = parabola_peak(score(kp, c.j, c.kx, c.ky), c.r, score(kn, c.j, c.kx, c.ky));
  }
  if (scales && ls.valid_j(c.j - 1) && ls.valid_j(c.j + 1))
    c.ss = parabola_peak(score(c.k, c.j - 1, c.kx, c.ky), c.r, score(c.k, c.j + 1, c.kx, c.ky));
}

}  // namespace

Candidate climb(const LevelSearch& ls, const VariantFn& variant, Candidate c) {
  ClimbMemo score(ls, variant);
  const bool angles = c.k >= 0 && ls.angles() > 1, scales = c.k >= 0 && ls.scales() > 1;
  c.r = score(c.k, c.j, c.kx, c.ky);
  for (int step = 0; step < kMaxClimbSteps; ++step) {
    int bx = c.kx, by = c.ky;
    double best = c.r;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const double r = score(c.k, c.j, c.kx + dx, c.ky + dy);
        if (r > best) best = r, bx = c.kx + dx, by = c.ky + dy;
      }
    if (bx != c.kx || by != c.ky) {
      c.kx = bx, c.ky = by, c.r = best;
      continue;
    }
    if (angles && climb_axis(ls, score, c, 0)) continue;
    if (!(scales && climb_axis(ls, score, c, 1))) break;
  }
  sub_steps(ls, score, c, angles, scales);
  const ModelLevel& ml = ls.level();
  if (c.k >= 0) c.angle = ml.angles_deg[size_t(c.k)];
  if (c.k >= 0) c.scale = ml.scales[size_t(c.j)];
  return c;
}

Candidate climb_on_demand(const LevelSearch& ls, Candidate c) {
  const ModelLevel& ml = ls.level();
  const TemplateVariant one = make_variant(rotate_model(ml.values, ml.mask, ml.center_x, ml.center_y, c.angle, c.scale),
                                           c.angle, c.scale, false);
  c.k = -1, c.j = -1;
  c.predicted = false;
  const VariantFn fn = [&one](int, int) { return &one; };
  return climb(ls, fn, c);
}

const TemplateVariant* LevelVariants::operator()(int k, int j) {
  if (k < 0 || j < 0) return nullptr;
  auto& h = held_[size_t(k) + size_t(ml_.angle_count()) * size_t(j)];
  if (!h) h = ml_.variant(k, j);
  return h.get();
}

}  // namespace multiscope::match
