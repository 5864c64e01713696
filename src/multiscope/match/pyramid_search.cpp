#include "multiscope/match/pyramid_search.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "multiscope/image/pyramid.h"
#include "multiscope/match/candidates.h"
#include "multiscope/match/final_pose.h"
#include "multiscope/match/overlap.h"

namespace multiscope::match {

namespace {

// A candidate must keep r >= r_min * kLevelDecay^level at coarse levels, where
// blur and the angle step lower the score of a true match.
constexpr double kLevelDecay = 0.9;
// When a crowd of candidates passes (a periodic scene), those further than
// this (plus kMarginPerLevel per level) below the max_results-th best are
// dropped; the margin is wide so that the global best survives.
constexpr double kMarginBase = 0.1;
constexpr double kMarginPerLevel = 0.05;
// Top-level maxima this far below the threshold are not candidates at all.
constexpr double kTopFloorBelowThreshold = 0.3;
// Once max_results distinct matches are found at full resolution, a
// candidate must be able to beat the weakest of them (r_bar): at level l it
// needs r >= r_bar - kBarBase - kBarPerLevel * l. Coarse levels can rank a
// true copy far under its full-resolution r: an odd offset puts it half a
// pixel off the level's grid, which costs fine texture 0.2 of r at level 1
// (NccSearchPeriodic); the slack is wider than that.
constexpr double kBarBase = 0.25;
constexpr double kBarPerLevel = 0.05;
// The best top-level candidates followed to full resolution before the rest.
constexpr int kMaxProbes = 3;
// A turned variant's discrete r at full resolution this far under the
// minimum cannot pass after refinement (the exact model's cannot pass below it).
constexpr double kFinishSlack = 0.05;
// Searches for matches of at least this r start at the model's sharp top
// level (if it has one): one level coarser costs the exhaustive scan 32
// times less, and ranks matches this good as well; weaker ones (scores
// under 25) need the finer level's ranking.
constexpr double kSharpTopMinR = 0.5;
// Predicted candidates this far under the bar get no discrete fallback.
constexpr double kFallbackSlack = 0.1;
// Once the bar is at least kGiveUpMinBar, a candidate whose refinement stays
// kGiveUpSlack under it (r over the refiner's high-gradient pixels, after its
// first steps) is given up. Over the test suite and the photograph
// benchmarks, a candidate that ended at r >= 0.8 had an r there at most 0.05
// under its final r; weaker ones lag by up to 0.36 (their pixels' poses are
// still off), so a lower bar gives nothing up.
constexpr double kGiveUpMinBar = 0.8;
constexpr double kGiveUpSlack = 0.15;

class PyramidSearch {
 public:
  PyramidSearch(const NccModel& model, const Frame& frame, const SearchOptions& opt, SearchStats* stats);
  std::vector<Match> run();

 private:
  struct Level {
    std::unique_ptr<LevelSearch> ls;
    std::unique_ptr<LevelVariants> variants;
    VariantFn fn;
  };
  double thresh(int l) const {
    const double from_bar = bar_ - (l == 0 ? kFinishSlack : kBarBase + kBarPerLevel * l);
    return std::max(r_min_ * std::pow(kLevelDecay, l), from_bar);
  }
  double margin(int l) const { return kMarginBase + kMarginPerLevel * l; }
  void count(int l, size_t n) const {
    if (stats_) stats_->candidates[size_t(l)] += int(n);
  }
  std::vector<Candidate> top_candidates();
  Candidate carry(const Candidate& c, int l);
  std::vector<Candidate> refine_level(int l, const std::vector<Candidate>& cands);
  void probe(std::vector<Candidate>& cands);
  bool probed_pose(const Candidate& c, int l) const;
  void finish_all(std::vector<Candidate> cands);
  void finish(const Candidate& c, bool fallback = true);
  bool near_found(const Candidate& c) const;

  const NccModel& model_;
  const Frame& frame_;
  const SearchOptions& opt_;
  SearchStats* stats_;
  const SearchWindow win_;
  const double r_min_;
  const CorrSumsFn fn_;
  std::vector<Level> levels_;  // 0 .. top - 1
  std::unique_ptr<FinalPose> final_;
  bool exact0_ = false;                         // level 0 is the unresampled model: its discrete r is the final r
  std::vector<Match> found_;                    // passing matches, work coordinates
  std::vector<std::vector<Candidate>> probed_;  // per level, the poses the finished probes climbed to
  double bar_ = 0;                              // r of the max_results-th distinct found match (0: not that many)
};

PyramidSearch::PyramidSearch(const NccModel& model, const Frame& frame, const SearchOptions& opt, SearchStats* stats)
    : model_(model),
      frame_(frame),
      opt_(opt),
      stats_(stats),
      win_{opt.angles, opt.scales},
      r_min_(std::sqrt(opt.min_score / 100.0)),
      fn_(best_corr_sums()) {
  for (int l = 0; l < std::max(1, frame.top); ++l) {
    Level lv;
    const ModelLevel& ml = model.level(l);
    lv.ls = std::make_unique<LevelSearch>(ml, frame.levels[size_t(l)], frame.centre_box(l), l == 0, win_, fn_);
    lv.variants = std::make_unique<LevelVariants>(ml);
    lv.fn = lv.variants->fn();
    levels_.push_back(std::move(lv));
  }
  final_ = std::make_unique<FinalPose>(model, frame.top, frame.work, *levels_[0].ls, win_, frame.region_in_work(),
                                       opt.subpixel);
  const ModelLevel& l0 = model.level(0);
  exact0_ = l0.angle_count() == 1 && l0.scale_count() == 1 && !l0.on_demand && l0.variant(0, 0)->exact;
  if (stats_) *stats_ = SearchStats{frame.top, std::vector<int>(size_t(frame.top) + 1, 0), 0};
}

std::vector<Candidate> PyramidSearch::top_candidates() {
  const int top = frame_.top;
  const ModelLevel& ml = model_.level(top);
  const LevelSearch ls(ml, frame_.levels[size_t(top)], frame_.centre_box(top), top == 0, win_, fn_);
  // The model's top level keeps its variants; a finer top (a small image)
  // makes them here.
  std::vector<std::shared_ptr<const TemplateVariant>> held;
  std::vector<const TemplateVariant*> vars;
  for (int j = 0; j < ml.scale_count(); ++j)
    for (int k = 0; k < ml.angle_count(); ++k) {
      held.push_back(ml.variant(k, j, true));
      vars.push_back(held.back().get());
    }
  const float floor_r = float(std::max(0.0, thresh(top) - kTopFloorBelowThreshold));
  std::vector<Candidate> cands = search_top(ls, vars, frame_.levels[size_t(top)].mat, floor_r);
  if (top > 0) count(top, cands.size());
  prune(cands, thresh(top), opt_.max_results, margin(top), ml.angle_step_deg, ml.scale_step, true);
  return cands;
}

// A coarse candidate's pose predicted at the next finer level (keys double).
Candidate predict(const Candidate& c, const ModelLevel& coarse, const ModelLevel& fine, const LevelSearch& ls,
                  const SearchWindow& win) {
  const double cfx = coarse.center_x - std::floor(coarse.center_x), cfy = coarse.center_y - std::floor(coarse.center_y);
  const double cx = 2.0 * (c.kx + cfx + c.sx) + 0.5, cy = 2.0 * (c.ky + cfy + c.sy) + 0.5;
  const double angle = win.clamp_angle(c.angle + c.sa * (c.k >= 0 ? coarse.angle_step_deg : 0.0));
  const double scale = win.clamp_scale(c.scale * std::exp(c.ss * (c.k >= 0 ? coarse.scale_step : 0.0)));
  Candidate start;
  start.kx = int(std::lround(cx - ls.frac_x()));
  start.ky = int(std::lround(cy - ls.frac_y()));
  ls.clamp_key(start.kx, start.ky);
  start.r = c.r;
  if (fine.on_demand) {
    // Wide range at full resolution: no stored rotations. The pose refiner
    // starts from this prediction (FinalPose falls back to the discrete climb).
    start.k = -1, start.j = -1;
    start.angle = angle, start.scale = scale;
    start.sx = cx - ls.frac_x() - start.kx;
    start.sy = cy - ls.frac_y() - start.ky;
    start.predicted = true;
    return start;
  }
  start.k = fine.nearest_angle(angle);
  if (!ls.valid_k(start.k)) start.k = fine.nearest_angle(win.clamp_angle(angle));
  start.j = fine.nearest_scale(scale);
  if (!ls.valid_j(start.j)) start.j = fine.nearest_scale(win.clamp_scale(scale));
  return start;
}

Candidate PyramidSearch::carry(const Candidate& c, int l) {
  Level& lv = levels_[size_t(l)];
  const Candidate start = predict(c, model_.level(l + 1), model_.level(l), *lv.ls, win_);
  if (start.predicted) return opt_.subpixel ? start : climb_on_demand(*lv.ls, start);
  return climb(*lv.ls, lv.fn, start);
}

std::vector<Candidate> PyramidSearch::refine_level(int l, const std::vector<Candidate>& cands) {
  const ModelLevel& fine = model_.level(l);
  std::vector<Candidate> next;
  for (const Candidate& c : cands) {
    const Candidate d = carry(c, l);
    if (!probed_pose(d, l)) next.push_back(d);
  }
  if (l > 0) count(l, next.size());                            // level 0 counts what it finishes
  if (l == 0 && fine.on_demand && opt_.subpixel) return next;  // scored at full resolution, after refinement
  // Once the bar is set, its slack is what keeps a poorly ranked better
  // match: the few best below the threshold are not kept as well.
  prune(next, thresh(l), l == 0 ? 1 << 30 : opt_.max_results, margin(l), fine.angle_step_deg, fine.scale_step,
        bar_ == 0);
  return next;
}

// True when the candidate (at full resolution) is a pose already found:
// within a pixel and a half and 1.5 steps of it. (At coarse levels poses this
// close can still lead to different matches.)
bool PyramidSearch::near_found(const Candidate& c) const {
  if (found_.empty()) return false;
  const int l = 0;
  const ModelLevel& ml = model_.level(l);
  const double fx = ml.center_x - std::floor(ml.center_x), fy = ml.center_y - std::floor(ml.center_y);
  const double x = c.kx + fx + c.sx, y = c.ky + fy + c.sy;
  for (const Match& m : found_)
    if (std::abs(image::from_level0(m.x, l) - x) <= 1.5 && std::abs(image::from_level0(m.y, l) - y) <= 1.5 &&
        std::abs(wrap_deg(m.angle_deg - c.angle)) <= 1.5 * ml.angle_step_deg + 1e-9 &&
        std::abs(std::log(m.scale / c.scale)) <= 1.5 * ml.scale_step + 1e-9)
      return true;
  return false;
}

// True when a finished probe climbed to the same pose at level l (prune's
// test for one pose): a candidate there would be refined into the same match.
bool PyramidSearch::probed_pose(const Candidate& c, int l) const {
  if (size_t(l) >= probed_.size()) return false;
  const ModelLevel& ml = model_.level(l);
  for (const Candidate& p : probed_[size_t(l)])
    if (std::abs(p.kx - c.kx) <= 1 && std::abs(p.ky - c.ky) <= 1 &&
        std::abs(wrap_deg(p.angle - c.angle)) <= 1.5 * ml.angle_step_deg + 1e-9 &&
        std::abs(std::log(p.scale / c.scale)) <= 1.5 * ml.scale_step + 1e-9)
      return true;
  return false;
}

void PyramidSearch::finish(const Candidate& c, bool fallback) {
  auto m = final_->finish(c, fallback, bar_ >= kGiveUpMinBar ? bar_ - kGiveUpSlack : -2.0);
  if (stats_) ++stats_->candidates[0];
  if (!m || m->score + 1e-9 < opt_.min_score) return;
  found_.push_back(*m);
  // The bar: the max_results-th best of the distinct found matches.
  const auto kept = suppress_overlaps(found_, model_.width(), model_.height(), opt_.max_overlap, opt_.max_results);
  bar_ = int(kept.size()) == opt_.max_results ? kept.back().r : 0.0;
}

// The best top-level candidates followed to full resolution at once: a
// strong match found so raises the bar every other candidate must clear.
// A probe that falls under a level's threshold goes back to the others.
void PyramidSearch::probe(std::vector<Candidate>& cands) {
  int probes = 0;
  probed_.assign(size_t(frame_.top), {});
  for (size_t i = 0; i < cands.size() && probes < kMaxProbes && bar_ == 0;) {
    std::vector<Candidate> path(size_t(frame_.top));
    Candidate c = cands[i];
    bool kept = true;
    for (int l = frame_.top - 1; l >= 0 && kept; --l) {
      c = carry(c, l);
      path[size_t(l)] = c;
      kept = c.predicted || c.r >= thresh(l);
    }
    ++probes;
    if (!kept) {
      ++i;
      continue;
    }
    finish(c);
    for (int l = 0; l < frame_.top; ++l)
      if (!path[size_t(l)].predicted) probed_[size_t(l)].push_back(path[size_t(l)]);
    cands.erase(cands.begin() + std::ptrdiff_t(i));
  }
  if (stats_) stats_->probed = probes;
}

void PyramidSearch::finish_all(std::vector<Candidate> cands) {
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) { return a.r > b.r; });
  for (const Candidate& c : cands) {
    if (near_found(c)) continue;
    // A predicted candidate carries its r from level 1; a climbed one its
    // discrete r here, which refinement can raise only for turned variants.
    if (c.predicted ? c.r < thresh(1) : c.r < std::max(r_min_ - (exact0_ ? 1e-9 : kFinishSlack), thresh(0))) continue;
    // Far under the bar, a prediction the refiner cannot follow is not worth
    // turning the model for: the refiner follows any true match from there.
    finish(c, !(c.predicted && bar_ > 0 && c.r < bar_ - kFallbackSlack));
  }
}

std::vector<Match> PyramidSearch::run() {
  std::vector<Candidate> cands = top_candidates();
  if (frame_.top > 0) probe(cands);
  for (int l = frame_.top - 1; l >= 0; --l) cands = refine_level(l, cands);
  finish_all(std::move(cands));
  for (Match& m : found_) m.x += frame_.crop.x, m.y += frame_.crop.y;
  return found_;
}

}  // namespace

cv::Rect2d Frame::centre_box(int l) const {
  const cv::Rect r = region_in_work();
  if (l == 0) return cv::Rect2d(r.x, r.y, r.width, r.height);
  const double x0 = image::from_level0(r.x - 0.5, l), x1 = image::from_level0(r.x + r.width - 0.5, l);
  const double y0 = image::from_level0(r.y - 0.5, l), y1 = image::from_level0(r.y + r.height - 0.5, l);
  return cv::Rect2d(x0, y0, x1 - x0, y1 - y0);
}

Frame make_frame(const NccModel& model, const cv::Mat& image, const SearchOptions& opt, const cv::Rect& region) {
  Frame f;
  f.region = region;
  // Crop to what the region can reach: a tracking window costs what it covers.
  const int top_req = opt.top_level >= 0                                  ? opt.top_level
                      : std::sqrt(opt.min_score / 100.0) >= kSharpTopMinR ? model.sharp_top_level()
                                                                          : model.top_level();
  const int reach = int(std::ceil(std::hypot(model.width(), model.height()) / 2.0 * opt.scales.max)) + (2 << top_req);
  f.crop = cv::Rect(region.x - reach, region.y - reach, region.width + 2 * reach, region.height + 2 * reach) &
           cv::Rect(0, 0, image.cols, image.rows);
  f.work = image(f.crop);
  f.pyr.push_back(f.work);
  for (int l = 1; l <= top_req; ++l) {
    cv::Mat half;
    image::box_halve(f.pyr.back(), half);
    if (half.empty()) break;
    f.pyr.push_back(half);
  }
  // Start at the coarsest level where the model (some variant of it) fits.
  auto fits = [&](int l) {
    const ModelLevel& ml = model.level(l);
    const cv::Mat& p = f.pyr[size_t(l)];
    if (ml.variants.empty()) return ml.values.cols <= p.cols && ml.values.rows <= p.rows;
    for (const auto& v : ml.variants)
      if (v.width <= p.cols && v.height <= p.rows) return true;
    return false;
  };
  f.top = std::min(top_req, int(f.pyr.size()) - 1);
  while (f.top > 0 && !fits(f.top)) --f.top;
  for (int l = 0; l <= f.top; ++l) {
    const cv::Mat& m = f.pyr[size_t(l)];
    f.levels.push_back({m, l == 0 ? image.dataend : m.dataend, m.cols, m.rows});
  }
  return f;
}

std::vector<Match> pyramid_search(const NccModel& model, const Frame& frame, const SearchOptions& options,
                                  SearchStats* stats) {
  return PyramidSearch(model, frame, options, stats).run();
}

}  // namespace multiscope::match
