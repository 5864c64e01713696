#include "multiscope/match/ncc_search.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "multiscope/common/error.h"
#include "multiscope/image/grey.h"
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
constexpr double kPi = 3.14159265358979323846;

std::string rect_text(const cv::Rect& r) {
  std::ostringstream s;
  s << r.x << "," << r.y << "," << r.width << "," << r.height;
  return s.str();
}

void validate_options(const NccModel& model, const cv::Mat& image, const SearchOptions& opt) {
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
  validate(opt.scales, "search scales");
  if (!model.options().scales.covers(opt.scales))
    throw InputError("search scales: the model was made for " + to_string(model.options().scales) +
                     ", which does not cover " + to_string(opt.scales));
  if (opt.top_level < -1 || opt.top_level > model.top_level())
    throw InputError("top level: must be -1 (automatic) or 0.." + std::to_string(model.top_level()));
}

// Where the model centre may lie, in image pixels: the whole image, or the
// requested region, which must admit a placement.
cv::Rect checked_region(const NccModel& model, const cv::Mat& image, const SearchOptions& opt) {
  const cv::Rect all(0, 0, image.cols, image.rows);
  if (!opt.region) return all;
  const cv::Rect r = *opt.region;
  if (r.width <= 0 || r.height <= 0) throw InputError("region: width and height must be positive");
  const cv::Rect region = r & all;
  if (region.area() == 0) throw InputError("region " + rect_text(r) + ": lies outside the image");
  if (!region_admits_placement(model, image.size(), region, opt))
    throw InputError("region " + rect_text(r) + ": admits no placement of the " + std::to_string(model.width()) + "x" +
                     std::to_string(model.height()) + " model inside the " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + " image (its centre must lie in the region)");
  return region;
}

// The image side of one search: the crop the region can reach, its box
// pyramid (levels padded for the kernel) and the level the search starts at.
struct Frame {
  cv::Rect region, crop;  // image coordinates
  cv::Mat work;           // image(crop)
  std::vector<cv::Mat> pyr;
  std::vector<LevelImage> levels;
  int top = 0;

  cv::Rect region_in_work() const { return region - crop.tl(); }
  // Continuous centre interval of the region at level l.
  cv::Rect2d centre_box(int l) const {
    const cv::Rect r = region_in_work();
    if (l == 0) return cv::Rect2d(r.x, r.y, r.width, r.height);
    const double x0 = image::from_level0(r.x - 0.5, l), x1 = image::from_level0(r.x + r.width - 0.5, l);
    const double y0 = image::from_level0(r.y - 0.5, l), y1 = image::from_level0(r.y + r.height - 0.5, l);
    return cv::Rect2d(x0, y0, x1 - x0, y1 - y0);
  }
};

Frame make_frame(const NccModel& model, const cv::Mat& image, const SearchOptions& opt, const cv::Rect& region) {
  Frame f;
  f.region = region;
  // Crop to what the region can reach: a tracking window costs what it covers.
  const int top_req = opt.top_level >= 0 ? opt.top_level : model.top_level();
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

struct Search {
  const NccModel& model;
  const Frame& frame;
  const SearchWindow& win;
  const SearchOptions& opt;
  double r_min;
  CorrSumsFn fn;
  SearchStats* stats;

  double thresh(int l) const { return r_min * std::pow(kLevelDecay, l); }
  double margin(int l) const { return kMarginBase + kMarginPerLevel * l; }
  void count(int l, size_t n) const {
    if (stats) stats->candidates[size_t(l)] = int(n);
  }
};

std::vector<Candidate> top_candidates(const Search& s) {
  const int top = s.frame.top;
  const ModelLevel& ml = s.model.level(top);
  const LevelSearch ls(ml, s.frame.levels[size_t(top)], s.frame.centre_box(top), top == 0, s.win, s.fn);
  // The model's top level keeps its variants; a coarser top level than the
  // image allows makes them here (small images only).
  std::vector<std::shared_ptr<const TemplateVariant>> held;
  std::vector<const TemplateVariant*> vars;
  for (int j = 0; j < ml.scale_count(); ++j)
    for (int k = 0; k < ml.angle_count(); ++k) {
      held.push_back(ml.variant(k, j, true));
      vars.push_back(held.back().get());
    }
  const float floor_r = float(std::max(0.0, s.thresh(top) - kTopFloorBelowThreshold));
  std::vector<Candidate> cands = search_top(ls, vars, s.frame.levels[size_t(top)].mat, floor_r);
  s.count(top, cands.size());
  prune(cands, s.thresh(top), s.opt.max_results, s.margin(top), ml.angle_step_deg, ml.scale_step);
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

// Carries the candidates from level l + 1 to level l: predicted, climbed, pruned.
std::vector<Candidate> refine_level(const Search& s, int l, const std::vector<Candidate>& cands) {
  const ModelLevel& coarse = s.model.level(l + 1);
  const ModelLevel& fine = s.model.level(l);
  const LevelSearch ls(fine, s.frame.levels[size_t(l)], s.frame.centre_box(l), l == 0, s.win, s.fn);
  LevelVariants variants(fine);
  const VariantFn fn = variants.fn();
  std::vector<Candidate> next;
  for (const Candidate& c : cands) {
    const Candidate start = predict(c, coarse, fine, ls, s.win);
    if (start.predicted)
      next.push_back(s.opt.subpixel ? start : climb_on_demand(ls, start));
    else
      next.push_back(climb(ls, fn, start));
  }
  s.count(l, next.size());
  if (l == 0 && fine.on_demand && s.opt.subpixel) return next;  // scored at full resolution, after refinement
  prune(next, s.thresh(l), l == 0 ? 1 << 30 : s.opt.max_results, s.margin(l), fine.angle_step_deg, fine.scale_step);
  return next;
}

std::vector<Match> finish_all(const Search& s, const std::vector<Candidate>& cands) {
  const Frame& f = s.frame;
  const LevelSearch ls0(s.model.level(0), f.levels[0], f.centre_box(0), true, s.win, s.fn);
  const FinalPose final_pose(s.model, f.top, f.work, ls0, s.win, f.region_in_work(), s.opt.subpixel);
  std::vector<Match> found;
  for (const Candidate& c : cands) {
    auto m = final_pose.finish(c);
    if (!m || m->score + 1e-9 < s.opt.min_score) continue;
    m->x += f.crop.x, m->y += f.crop.y;
    found.push_back(*m);
  }
  return found;
}

// The centre pixels where a w x h support box (offset in the model as given)
// lies inside an image of `size`, turned and scaled about the model centre,
// meet the region. Angle 0 at scale 1 is exact: integer placements, as
// eq. 3.4 is defined; other poses allow a pixel of slack (never refuse a
// placement the search could make).
bool placement_meets(const cv::Rect& support, double cx, double cy, cv::Size size, const cv::Rect& region,
                     double angle_deg, double scale) {
  double lo[2], hi[2];
  if (angle_deg == 0.0 && scale == 1.0) {
    lo[0] = std::floor(-support.x + cx + 0.5), hi[0] = std::floor(size.width - support.x - support.width + cx + 0.5);
    lo[1] = std::floor(-support.y + cy + 0.5), hi[1] = std::floor(size.height - support.y - support.height + cy + 0.5);
  } else {
    const double a = angle_deg * kPi / 180.0, c = scale * std::cos(a), s = scale * std::sin(a);
    double ext[4] = {1e300, -1e300, 1e300, -1e300};
    for (double u : {support.x - 0.5 - cx, support.x + support.width - 0.5 - cx})
      for (double v : {support.y - 0.5 - cy, support.y + support.height - 0.5 - cy}) {
        const double qx = c * u + s * v, qy = -s * u + c * v;
        ext[0] = std::min(ext[0], qx), ext[1] = std::max(ext[1], qx);
        ext[2] = std::min(ext[2], qy), ext[3] = std::max(ext[3], qy);
      }
    lo[0] = std::floor(-0.5 - ext[0]) - 1, hi[0] = std::ceil(size.width - 0.5 - ext[1]) + 1;
    lo[1] = std::floor(-0.5 - ext[2]) - 1, hi[1] = std::ceil(size.height - 0.5 - ext[3]) + 1;
  }
  return std::max(lo[0], double(region.x)) <= std::min(hi[0], double(region.x + region.width - 1)) &&
         std::max(lo[1], double(region.y)) <= std::min(hi[1], double(region.y + region.height - 1));
}

}  // namespace

bool region_admits_placement(const NccModel& model, cv::Size image_size, const cv::Rect& region_in,
                             const SearchOptions& opt) {
  const cv::Rect region = region_in & cv::Rect(cv::Point(0, 0), image_size);
  if (region.area() == 0) return false;
  const cv::Rect support = cv::boundingRect(model.mask());
  const double cx = (model.width() - 1) / 2.0, cy = (model.height() - 1) / 2.0;
  const double scale = opt.scales.min;  // the smallest box
  const AngleRange& a = opt.angles;
  if (placement_meets(support, cx, cy, image_size, region, a.min_deg, scale)) return true;
  if (a.min_deg == a.max_deg) return false;
  // Every degree of the range (and its end): the box's extents change slowly.
  const SearchWindow win{a, opt.scales};
  for (int d = int(std::floor(a.min_deg)) + 1; d < a.max_deg + 1; ++d) {
    const double angle = std::min(double(d), a.max_deg);
    if (win.angle_in(angle, 1e-9) && placement_meets(support, cx, cy, image_size, region, angle, scale)) return true;
  }
  return false;
}

std::vector<Match> find_matches(const NccModel& model, const cv::Mat& image_in, const SearchOptions& opt,
                                SearchStats* stats) {
  const cv::Mat image = image::to_grey8(image_in, "image");
  validate_options(model, image, opt);
  const cv::Rect region = checked_region(model, image, opt);
  const Frame frame = make_frame(model, image, opt, region);
  const SearchWindow win{opt.angles, opt.scales};
  if (stats) *stats = SearchStats{frame.top, std::vector<int>(size_t(frame.top) + 1, 0), 0};
  const Search s{model, frame, win, opt, std::sqrt(opt.min_score / 100.0), best_corr_sums(), stats};

  std::vector<Candidate> cands = top_candidates(s);
  for (int l = frame.top - 1; l >= 0; --l) cands = refine_level(s, l, cands);
  return suppress_overlaps(finish_all(s, cands), model.width(), model.height(), opt.max_overlap, opt.max_results);
}

}  // namespace multiscope::match
