#include "multiscope/match/ncc_search.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "multiscope/common/error.h"
#include "multiscope/image/grey.h"
#include "multiscope/image/pyramid.h"
#include "multiscope/match/overlap.h"
#include "multiscope/match/placement_scan.h"

namespace multiscope::match {

namespace {

constexpr double kInvalid = -2.0;
// A candidate must keep r >= r_min * kLevelDecay^level at coarse levels, where
// blur and the angle step lower the score of a true match.
constexpr double kLevelDecay = 0.9;
// When a crowd of candidates passes (a periodic scene), those further than
// this (plus kMarginPerLevel per level) below the max_results-th best are
// dropped; the margin is wide so that the global best survives.
constexpr double kMarginBase = 0.1;
constexpr double kMarginPerLevel = 0.05;
constexpr size_t kMaxCandidates = 4096;
// Candidates kept below the threshold in a scene without a strong match,
// and how far above the threshold a strong match stands.
constexpr size_t kWeakCandidates = 16;
constexpr double kStrongMargin = 0.25;
constexpr double kClearLead = 0.15;
// Top-level maxima this far below the threshold are not candidates at all.
constexpr double kTopFloorBelowThreshold = 0.3;
// Above this many passing candidates the margin rule thins them.
constexpr size_t kCrowd = 64;
constexpr int kMaxClimbSteps = 8;
// Half a pixel cell, a hair less so that rounding keeps the placement.
constexpr double kCellHalf = 0.4999;

// An image level as the kernel reads it. The kernel reads whole 16-pixel
// chunks past a template's last column (multiplied by zero coefficients);
// `limit` is the end of memory that may be read, and placements whose reads
// would pass it are copied to a zero-padded scratch first.
struct LevelImage {
  cv::Mat mat;
  const uint8_t* limit = nullptr;
  int w = 0, h = 0;
};
LevelImage level_image(const cv::Mat& m, const uint8_t* limit) { return {m, limit, m.cols, m.rows}; }

struct Candidate {
  int kx = 0, ky = 0;  // integer centre key: centre = key + the level's fractional centre
  int k = -1;          // variant index at its level; -1 = made on demand
  double angle = 0;    // the variant's angle, degrees
  double r = kInvalid;
  double sx = 0, sy = 0, sa = 0;  // sub-pixel offsets: px, px, angle steps
  bool predicted = false;         // pose predicted from the coarser level, not climbed here
};

double parabola_peak(double a, double b, double c) {
  const double den = a - 2 * b + c;
  if (!(den < 0) || a <= kInvalid || c <= kInvalid) return 0.0;
  return std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
}

// The angles a search may use: the search range, with half a level step of
// slack at coarse levels so that its ends are reachable.
struct AngleWindow {
  AngleRange range;
  bool in(double a, double tol) const {
    if (range.full_circle()) return true;
    double d = std::fmod(a - range.min_deg + tol, 360.0);
    if (d < 0) d += 360.0;
    return d <= (range.max_deg - range.min_deg) + 2 * tol + 1e-9;
  }
  double clamp(double a) const {
    if (in(a, 0)) return range.max_deg - range.min_deg == 0 ? range.min_deg : a;
    auto dist = [](double x, double y) { return std::abs(wrap_deg(x - y)); };
    return dist(a, range.min_deg) <= dist(a, range.max_deg) ? range.min_deg : range.max_deg;
  }
};

class LevelSearch {
 public:
  LevelSearch(const ModelLevel& ml, const LevelImage& img, cv::Rect2d centre_box, bool exact_region,
              const AngleWindow& win, CorrSumsFn fn)
      : ml_(ml), img_(img), box_(centre_box), exact_(exact_region), fn_(fn) {
    frac_x_ = ml.center_x - std::floor(ml.center_x);
    frac_y_ = ml.center_y - std::floor(ml.center_y);
    ok_.resize(ml.angles_deg.size());
    for (size_t k = 0; k < ok_.size(); ++k)
      ok_[k] = win.in(ml.angles_deg[k], ml.level == 0 ? 1e-9 : ml.angle_step_deg / 2);
  }

  double frac_x() const { return frac_x_; }
  double frac_y() const { return frac_y_; }
  bool angle_ok(int k) const { return ok_[size_t(k)]; }
  int angles() const { return int(ok_.size()); }

  bool centre_allowed(int kx, int ky) const {
    const double cx = kx + frac_x_, cy = ky + frac_y_;
    if (exact_) {
      const double px = std::floor(cx + 0.5), py = std::floor(cy + 0.5);
      return px >= box_.x && px < box_.x + box_.width && py >= box_.y && py < box_.y + box_.height;
    }
    return cx >= box_.x - 1 && cx <= box_.x + box_.width + 1 && cy >= box_.y - 1 && cy <= box_.y + box_.height + 1;
  }

  double eval(const TemplateVariant& v, int kx, int ky) const {
    const int x = kx - int(std::floor(v.center_x)), y = ky - int(std::floor(v.center_y));
    if (x < 0 || y < 0 || x + v.width > img_.w || y + v.height > img_.h) return kInvalid;
    if (!centre_allowed(kx, ky)) return kInvalid;
    return v.ncc(sums(v, x, y));
  }

  // The kernel's sums for variant v with its box's top-left at (x, y).
  CorrSums sums(const TemplateVariant& v, int x, int y) const {
    const std::ptrdiff_t step = std::ptrdiff_t(img_.mat.step[0]);
    const uint8_t* p = img_.mat.ptr<uint8_t>(y) + x;
    if (p + (v.height - 1) * step + v.stride <= img_.limit)
      return fn_(v.coef.data(), v.mask.data(), v.stride, v.height, p, step);
    scratch_.assign(size_t(v.height) * v.stride, 0);
    const int cols = std::min(v.stride, img_.w - x);
    for (int r = 0; r < v.height; ++r) std::memcpy(&scratch_[size_t(r) * v.stride], p + r * step, size_t(cols));
    return fn_(v.coef.data(), v.mask.data(), v.stride, v.height, scratch_.data(), v.stride);
  }

  // The nearest key whose centre the region allows.
  void clamp_key(int& kx, int& ky) const {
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

  // Key range where variant v fits the image, as [lo, hi] per axis.
  void key_range(const TemplateVariant& v, int& x0, int& x1, int& y0, int& y1) const {
    const int fx = int(std::floor(v.center_x)), fy = int(std::floor(v.center_y));
    x0 = fx, x1 = img_.w - v.width + fx;
    y0 = fy, y1 = img_.h - v.height + fy;
    x0 = std::max(x0, int(std::floor(box_.x - 1 - frac_x_)));
    x1 = std::min(x1, int(std::ceil(box_.x + box_.width + 1 - frac_x_)));
    y0 = std::max(y0, int(std::floor(box_.y - 1 - frac_y_)));
    y1 = std::min(y1, int(std::ceil(box_.y + box_.height + 1 - frac_y_)));
  }

  int wrap_k(int k) const {
    const int n = angles();
    if (ml_.wraps) return ((k % n) + n) % n;
    return k;
  }
  bool valid_k(int k) const { return k >= 0 && k < angles() && ok_[size_t(k)]; }

 private:
  const ModelLevel& ml_;
  const LevelImage& img_;
  cv::Rect2d box_;
  bool exact_;
  CorrSumsFn fn_;
  double frac_x_ = 0, frac_y_ = 0;
  std::vector<char> ok_;
  mutable std::vector<uint8_t> scratch_;
};

// Exhaustive search of the top level: every local maximum of r over
// (x, y, angle); prune() decides which are worth refining.
std::vector<Candidate> search_top(const ModelLevel& ml, const LevelSearch& ls, const cv::Mat& img8, float floor_r) {
  const int nk = ls.angles();
  int W = 0, H = 0;
  for (const auto& v : ml.variants) W = std::max(W, v.width), H = std::max(H, v.height);
  // Scores indexed by centre key; keys span the level image (plus slack).
  int kx_min = 1 << 30, kx_max = -(1 << 30), ky_min = 1 << 30, ky_max = -(1 << 30);
  std::vector<std::array<int, 4>> ranges(static_cast<size_t>(nk));
  for (int k = 0; k < nk; ++k) {
    auto& r = ranges[size_t(k)];
    ls.key_range(ml.variants[size_t(k)], r[0], r[1], r[2], r[3]);
    if (!ls.angle_ok(k) || r[0] > r[1] || r[2] > r[3]) continue;
    kx_min = std::min(kx_min, r[0]), kx_max = std::max(kx_max, r[1]);
    ky_min = std::min(ky_min, r[2]), ky_max = std::max(ky_max, r[3]);
  }
  std::vector<Candidate> out;
  if (kx_min > kx_max) return out;
  const int gw = kx_max - kx_min + 3, gh = ky_max - ky_min + 3;  // one cell of border
  std::vector<float> vol(size_t(nk) * gw * gh, float(kInvalid));
  auto at = [&](int k, int kx, int ky) -> float& {
    return vol[(size_t(k) * gh + size_t(ky - ky_min + 1)) * gw + size_t(kx - kx_min + 1)];
  };
  const ScanImage scan = make_scan_image(img8);
  std::vector<float> block;
  for (int k = 0; k < nk; ++k) {
    const auto& r = ranges[size_t(k)];
    if (!ls.angle_ok(k) || r[0] > r[1] || r[2] > r[3]) continue;
    const TemplateVariant& v = ml.variants[size_t(k)];
    const int fx = int(std::floor(v.center_x)), fy = int(std::floor(v.center_y));
    const int nx = r[1] - r[0] + 1;
    block.resize(size_t(nx) * (r[3] - r[2] + 1));
    scan_placements(scan, v, r[0] - fx, r[1] - fx, r[2] - fy, r[3] - fy, block.data());
    for (int ky = r[2]; ky <= r[3]; ++ky)
      for (int kx = r[0]; kx <= r[1]; ++kx)
        at(k, kx, ky) = ls.centre_allowed(kx, ky) ? block[size_t(ky - r[2]) * nx + (kx - r[0])] : float(kInvalid);
  }
  for (int k = 0; k < nk; ++k) {
    if (!ls.angle_ok(k)) continue;
    const int kp = ls.wrap_k(k - 1), kn = ls.wrap_k(k + 1);
    const bool has_p = kp >= 0 && kp < nk && kp != k, has_n = kn >= 0 && kn < nk && kn != k;
    for (int ky = ky_min; ky <= ky_max; ++ky)
      for (int kx = kx_min; kx <= kx_max; ++kx) {
        const float r = at(k, kx, ky);
        if (r < floor_r) continue;
        bool peak = true;
        for (int dy = -1; dy <= 1 && peak; ++dy)
          for (int dx = -1; dx <= 1 && peak; ++dx) {
            if ((dx || dy) && at(k, kx + dx, ky + dy) > r) peak = false;
            if (has_p && at(kp, kx + dx, ky + dy) > r) peak = false;
            if (has_n && at(kn, kx + dx, ky + dy) > r) peak = false;
          }
        if (!peak) continue;
        Candidate c;
        c.kx = kx, c.ky = ky, c.k = k, c.angle = ml.angles_deg[size_t(k)], c.r = r;
        c.sx = parabola_peak(at(k, kx - 1, ky), r, at(k, kx + 1, ky));
        c.sy = parabola_peak(at(k, kx, ky - 1), r, at(k, kx, ky + 1));
        if (has_p && has_n) c.sa = parabola_peak(at(kp, kx, ky), r, at(kn, kx, ky));
        out.push_back(c);
      }
  }
  return out;
}

// Hill-climbs from a predicted pose at a finer level: 3x3 positions, then the
// neighbouring angles, until neither moves.
Candidate climb(const ModelLevel& ml, const LevelSearch& ls, const std::vector<TemplateVariant>& variants,
                Candidate c) {
  // A climb visits a few dozen poses: a flat list beats a hash map here.
  struct Seen {
    int k, kx, ky;
    double r;
  };
  std::vector<Seen> memo;
  memo.reserve(48);
  auto score = [&](int k, int kx, int ky) {
    for (const Seen& m : memo)
      if (m.k == k && m.kx == kx && m.ky == ky) return m.r;
    const double r = ls.eval(variants[size_t(k < 0 ? 0 : k)], kx, ky);
    memo.push_back({k, kx, ky, r});
    return r;
  };
  const bool multi = c.k >= 0 && ls.angles() > 1;
  c.r = score(c.k, c.kx, c.ky);
  for (int step = 0; step < kMaxClimbSteps; ++step) {
    int bx = c.kx, by = c.ky;
    double best = c.r;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const double r = score(c.k, c.kx + dx, c.ky + dy);
        if (r > best) best = r, bx = c.kx + dx, by = c.ky + dy;
      }
    if (bx != c.kx || by != c.ky) {
      c.kx = bx, c.ky = by, c.r = best;
      continue;
    }
    if (!multi) break;
    int bk = c.k;
    for (int dk : {-1, 1}) {
      const int k2 = ls.wrap_k(c.k + dk);
      if (!ls.valid_k(k2) || k2 == c.k) continue;
      const double r = score(k2, c.kx, c.ky);
      if (r > best) best = r, bk = k2;
    }
    if (bk == c.k) break;
    c.k = bk, c.r = best;
  }
  c.sx = parabola_peak(score(c.k, c.kx - 1, c.ky), c.r, score(c.k, c.kx + 1, c.ky));
  c.sy = parabola_peak(score(c.k, c.kx, c.ky - 1), c.r, score(c.k, c.kx, c.ky + 1));
  c.sa = 0;
  if (multi) {
    const int kp = ls.wrap_k(c.k - 1), kn = ls.wrap_k(c.k + 1);
    if (ls.valid_k(kp) && ls.valid_k(kn) && kp != c.k && kn != c.k)
      c.sa = parabola_peak(score(kp, c.kx, c.ky), c.r, score(kn, c.kx, c.ky));
  }
  if (c.k >= 0) c.angle = ml.angles_deg[size_t(c.k)];
  return c;
}

// The discrete climb at full resolution with the model rotated to the
// candidate's one angle (wide angle ranges keep no level-0 rotations).
Candidate climb_on_demand(const ModelLevel& ml, const LevelSearch& ls, Candidate c) {
  std::vector<TemplateVariant> one{
      make_variant(rotate_model(ml.values, ml.mask, ml.center_x, ml.center_y, c.angle), c.angle)};
  c.k = -1;
  c.predicted = false;
  return climb(ml, ls, one, c);
}

// Keeps the candidates worth refining: one per pose, those above the
// level's threshold and, unless the scene is clearly strong (its
// max_results-th best well above the threshold), the best few below it too:
// a coarse level ranks weak matches poorly, and the global best must survive.
// Only a crowd of passing candidates is thinned by the margin rule.
void prune(std::vector<Candidate>& cs, double thresh, int max_results, double margin, double angle_step) {
  std::sort(cs.begin(), cs.end(), [](const Candidate& a, const Candidate& b) { return a.r > b.r; });
  const size_t nth = std::min(cs.size(), size_t(max_results));
  // Strong: the max_results-th best stands well above the threshold, or
  // passes it well clear of the next candidate (a clear winner).
  const bool strong =
      nth > 0 && (cs[nth - 1].r >= thresh + kStrongMargin ||
                  (cs[nth - 1].r >= thresh && (cs.size() == nth || cs[nth - 1].r - cs[nth].r >= kClearLead)));
  const size_t weak_quota = strong ? 0 : std::max<size_t>(kWeakCandidates, size_t(max_results));
  std::vector<Candidate> kept;
  size_t passing = 0, weak = 0;
  for (const Candidate& c : cs) {
    if (c.r <= kInvalid) break;
    const bool passes = c.r >= thresh;
    if (!passes && weak >= weak_quota) break;
    bool dup = false;
    for (const Candidate& k : kept)
      if (std::abs(k.kx - c.kx) <= 1 && std::abs(k.ky - c.ky) <= 1 &&
          std::abs(wrap_deg(k.angle - c.angle)) <= 1.5 * angle_step + 1e-9) {
        dup = true;
        break;
      }
    if (dup) continue;
    kept.push_back(c);
    (passes ? passing : weak) += 1;
    if (kept.size() >= kMaxCandidates) break;
  }
  if (passing > kCrowd && passing > size_t(max_results)) {
    const double floor_r = kept[size_t(max_results) - 1].r - margin;
    while (kept.size() > kCrowd && kept.back().r < floor_r) kept.pop_back();
  }
  cs.swap(kept);
}

}  // namespace

std::vector<Match> find_matches(const NccModel& model, const cv::Mat& image_in, const SearchOptions& opt) {
  const cv::Mat image = image::to_grey8(image_in, "image");
  if (model.width() > image.cols || model.height() > image.rows)
    throw InputError("model " + std::to_string(model.width()) + "x" + std::to_string(model.height()) +
                     " is larger than the image " + std::to_string(image.cols) + "x" + std::to_string(image.rows));
  if (!(opt.min_score >= 0.0 && opt.min_score <= 100.0)) throw InputError("min score: must be within 0..100");
  if (opt.max_results < 1) throw InputError("max results: must be at least 1");
  if (!(opt.max_overlap >= 0.0 && opt.max_overlap <= 1.0)) throw InputError("max overlap: must be within 0..1");
  validate(opt.angles, "search angles");
  if (!model.options().angles.covers(opt.angles))
    throw InputError("search angles: the model was made for " + std::to_string(model.options().angles.min_deg) + ":" +
                     std::to_string(model.options().angles.max_deg) + " degrees, which does not cover the request");
  if (opt.top_level < -1 || opt.top_level > model.top_level())
    throw InputError("top level: must be -1 (automatic) or 0.." + std::to_string(model.top_level()));

  // Where the model centre may lie, in image pixels.
  cv::Rect region(0, 0, image.cols, image.rows);
  if (opt.region) {
    const cv::Rect r = *opt.region;
    if (r.width <= 0 || r.height <= 0) throw InputError("region: width and height must be positive");
    region = r & cv::Rect(0, 0, image.cols, image.rows);
    if (region.area() == 0) throw InputError("region: lies outside the image");
  }
  // Crop to what the region can reach: a tracking window costs what it covers.
  const int top_req = opt.top_level >= 0 ? opt.top_level : model.top_level();
  const int reach = int(std::ceil(std::hypot(model.width(), model.height()) / 2.0)) + (2 << top_req);
  const cv::Rect crop =
      cv::Rect(region.x - reach, region.y - reach, region.width + 2 * reach, region.height + 2 * reach) &
      cv::Rect(0, 0, image.cols, image.rows);
  const cv::Mat work = image(crop);

  // Image pyramid (box means), padded for the kernel.
  std::vector<cv::Mat> pyr{work};
  for (int l = 1; l <= top_req; ++l) {
    cv::Mat half;
    image::box_halve(pyr.back(), half);
    if (half.empty()) break;
    pyr.push_back(half);
  }
  // Start at the coarsest level where some variant fits.
  int top = std::min(top_req, int(pyr.size()) - 1);
  auto fits = [&](int l) {
    const ModelLevel& ml = model.level(l);
    if (ml.variants.empty()) return ml.values.cols <= pyr[size_t(l)].cols && ml.values.rows <= pyr[size_t(l)].rows;
    for (const auto& v : ml.variants)
      if (v.width <= pyr[size_t(l)].cols && v.height <= pyr[size_t(l)].rows) return true;
    return false;
  };
  while (top > 0 && (model.level(top).variants.empty() || !fits(top))) --top;
  std::vector<LevelImage> levels;
  for (int l = 0; l <= top; ++l)
    levels.push_back(level_image(pyr[size_t(l)], l == 0 ? image.dataend : pyr[size_t(l)].dataend));

  const AngleWindow win{opt.angles};
  const double r_min = std::sqrt(opt.min_score / 100.0);
  const CorrSumsFn fn = best_corr_sums();
  auto centre_box = [&](int l) {
    // Continuous centre interval of the region at level l.
    const double x0 = image::from_level0(region.x - crop.x - 0.5, l);
    const double x1 = image::from_level0(region.x - crop.x + region.width - 0.5, l);
    const double y0 = image::from_level0(region.y - crop.y - 0.5, l);
    const double y1 = image::from_level0(region.y - crop.y + region.height - 0.5, l);
    return l == 0 ? cv::Rect2d(region.x - crop.x, region.y - crop.y, region.width, region.height)
                  : cv::Rect2d(x0, y0, x1 - x0, y1 - y0);
  };

  std::vector<Candidate> cands;
  {
    const ModelLevel& ml = model.level(top);
    LevelSearch ls(ml, levels[size_t(top)], centre_box(top), top == 0, win, fn);
    if (ml.variants.empty()) {
      // Level 0 as the top with on-demand rotation cannot happen: such models
      // always have a coarser level; fall through with no candidates.
    } else {
      cands = search_top(ml, ls, levels[size_t(top)].mat,
                         float(std::max(0.0, r_min * std::pow(kLevelDecay, top) - kTopFloorBelowThreshold)));
      if (std::getenv("MS_DEBUG_SEARCH")) std::fprintf(stderr, "top %d: %zu candidates\n", top, cands.size());
    }
    prune(cands, r_min * std::pow(kLevelDecay, top), opt.max_results, kMarginBase + kMarginPerLevel * top,
          ml.angle_step_deg);
  }
  for (int l = top - 1; l >= 0; --l) {
    const ModelLevel& coarse = model.level(l + 1);
    const ModelLevel& fine = model.level(l);
    LevelSearch ls(fine, levels[size_t(l)], centre_box(l), l == 0, win, fn);
    const double cfx = coarse.center_x - std::floor(coarse.center_x),
                 cfy = coarse.center_y - std::floor(coarse.center_y);
    std::vector<Candidate> next;
    for (const Candidate& c : cands) {
      const double cx = 2.0 * (c.kx + cfx + c.sx) + 0.5, cy = 2.0 * (c.ky + cfy + c.sy) + 0.5;
      const double step = c.k >= 0 ? coarse.angle_step_deg : 0.0;
      const double angle = win.clamp(c.angle + c.sa * step);
      Candidate start;
      start.kx = int(std::lround(cx - ls.frac_x()));
      start.ky = int(std::lround(cy - ls.frac_y()));
      ls.clamp_key(start.kx, start.ky);
      if (fine.variants.empty()) {
        // Wide range at full resolution: no precomputed rotations. The pose
        // refiner starts from this prediction; the discrete climb with the
        // model rotated to this angle is the fallback when it does not converge.
        start.k = -1;
        start.angle = angle;
        start.r = c.r;
        start.sx = cx - ls.frac_x() - start.kx;
        start.sy = cy - ls.frac_y() - start.ky;
        start.predicted = true;
        if (opt.subpixel) {
          next.push_back(start);
        } else {
          next.push_back(climb_on_demand(fine, ls, start));
        }
      } else {
        start.k = fine.nearest_angle(angle);
        if (!ls.valid_k(start.k)) start.k = fine.nearest_angle(win.clamp(angle));
        next.push_back(climb(fine, ls, fine.variants, start));
      }
    }
    cands.swap(next);
    if (l == 0 && fine.variants.empty() && opt.subpixel) break;  // scored below, after refinement
    if (std::getenv("MS_DEBUG_SEARCH")) std::fprintf(stderr, "level %d: %zu candidates\n", l, cands.size());
    prune(cands, r_min * std::pow(kLevelDecay, l), l == 0 ? 1 << 30 : opt.max_results,
          kMarginBase + kMarginPerLevel * l, fine.angle_step_deg);
  }

  // Full resolution: sub-pixel pose, exact score.
  const ModelLevel& l0 = model.level(0);
  const bool single_angle = opt.angles.min_deg == opt.angles.max_deg;
  const double frac_x = l0.center_x - std::floor(l0.center_x), frac_y = l0.center_y - std::floor(l0.center_y);
  const double step1 = top >= 1 ? model.level(1).angle_step_deg : l0.angle_step_deg;
  const TemplateVariant* exact0 = l0.variants.size() == 1 && l0.variants[0].exact ? &l0.variants[0] : nullptr;
  LevelSearch ls0(l0, levels[0], centre_box(0), true, win, fn);
  std::vector<Match> found;
  for (const Candidate& c : cands) {
    Pose p{c.kx + frac_x, c.ky + frac_y, c.angle};
    if (opt.subpixel) {
      p.x += c.sx, p.y += c.sy;
      if (c.k >= 0 && !single_angle) p.angle_deg = c.angle + c.sa * l0.angle_step_deg;
      const double max_shift = c.predicted ? 2.5 : 1.5;
      const double turn = std::max(2.0 * l0.angle_step_deg, step1);
      const Pose grid{c.kx + frac_x, c.ky + frac_y, p.angle_deg};
      auto q = model.refiner().refine(work, p, !single_angle, max_shift, turn);
      // A climbed pose is the best of its pixel cell's neighbours: the refined
      // optimum belongs in that cell (it leaves it only across a near-tie),
      // so it is kept there and r stays that of the best placement.
      if (q && !c.predicted) {
        if (std::abs(q->x - grid.x) > 1.0 || std::abs(q->y - grid.y) > 1.0) {
          q.reset();
        } else {
          q->x = std::clamp(q->x, grid.x - kCellHalf, grid.x + kCellHalf);
          q->y = std::clamp(q->y, grid.y - kCellHalf, grid.y + kCellHalf);
        }
      }
      if (q) {
        p = *q;
      } else if (c.predicted) {
        const Candidate d = climb_on_demand(l0, ls0, c);
        p = Pose{d.kx + frac_x + d.sx, d.ky + frac_y + d.sy, d.angle};
        auto q2 = model.refiner().refine(work, p, !single_angle, 1.5, turn);
        if (q2 && std::abs(q2->x - (d.kx + frac_x)) <= 1.0 && std::abs(q2->y - (d.ky + frac_y)) <= 1.0) {
          p = *q2;
          p.x = std::clamp(p.x, d.kx + frac_x - kCellHalf, d.kx + frac_x + kCellHalf);
          p.y = std::clamp(p.y, d.ky + frac_y - kCellHalf, d.ky + frac_y + kCellHalf);
        }
      }
      // The region bounds the reported centre: the pixel containing it.
      const double rx0 = region.x - crop.x - 0.5, ry0 = region.y - crop.y - 0.5;
      p.x = std::clamp(p.x, rx0, rx0 + region.width - 1e-6);
      p.y = std::clamp(p.y, ry0, ry0 + region.height - 1e-6);
    }
    p.angle_deg = wrap_deg(win.clamp(p.angle_deg));
    if (single_angle) p.angle_deg = opt.angles.min_deg;
    Match m;
    m.x = p.x + crop.x;
    m.y = p.y + crop.y;
    m.angle_deg = p.angle_deg;
    if (exact0 && wrap_deg(exact0->angle_deg) == wrap_deg(p.angle_deg)) {
      // The unresampled model: the kernel's integer sums are eq. 3.4 exactly.
      const int left = std::clamp(int(std::lround(p.x - exact0->center_x)), 0, work.cols - exact0->width);
      const int topy = std::clamp(int(std::lround(p.y - exact0->center_y)), 0, work.rows - exact0->height);
      m.r = exact0->ncc(ls0.sums(*exact0, left, topy));
    } else if (const auto r = model.scorer().ncc(p.angle_deg, work, p.x, p.y)) {
      m.r = *r;
    } else {  // near the image's edge: the turned model clamped inside it
      const RotatedModel rm = rotate_model(l0.values, l0.mask, l0.center_x, l0.center_y, p.angle_deg);
      if (rm.values.empty() || rm.values.cols > work.cols || rm.values.rows > work.rows) continue;
      const int left = std::clamp(int(std::lround(p.x - rm.center_x)), 0, work.cols - rm.values.cols);
      const int topy = std::clamp(int(std::lround(p.y - rm.center_y)), 0, work.rows - rm.values.rows);
      m.r = exact_ncc(rm, work, left, topy);
    }
    m.score = std::max(m.r, 0.0) * std::max(m.r, 0.0) * 100.0;
    if (m.score + 1e-9 >= opt.min_score) found.push_back(m);
  }
  return suppress_overlaps(found, model.width(), model.height(), opt.max_overlap, opt.max_results);
}

}  // namespace multiscope::match
