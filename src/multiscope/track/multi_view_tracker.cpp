#include "multiscope/track/multi_view_tracker.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/match/ncc_search.h"

namespace multiscope::track {

namespace {
constexpr double kPi = 3.14159265358979323846;

// True when the model's box, turned by angle_deg and scaled about p, lies inside the view.
bool box_fits(const geometry::ViewGeometry& g, const match::NccModel& m, cv::Point2d p, double angle_deg, double scale,
              double margin) {
  const double a = angle_deg * kPi / 180, c = std::cos(a), s = std::sin(a);
  const double hw = scale * m.width() / 2.0, hh = scale * m.height() / 2.0;
  for (const double u : {-hw, hw})
    for (const double v : {-hh, hh})
      if (!g.contains({p.x + c * u + s * v, p.y - s * u + c * v}, margin)) return false;
  return true;
}

// The object's centre from the model's matched centre and turn.
cv::Point2d object_center(cv::Point2d model_px, double turn_deg, cv::Point2d offset, double scale = 1.0) {
  const double a = turn_deg * kPi / 180, c = scale * std::cos(a), s = scale * std::sin(a);
  return {model_px.x + c * offset.x + s * offset.y, model_px.y - s * offset.x + c * offset.y};
}

// The scales to search: the model's range, or the part of it within
// `window` (a share) of `around`; 1:1 for a model without a range.
match::ScaleRange search_scales(const match::NccModel& m, double around, double window) {
  const match::ScaleRange r = m.options().scales;
  if (r.single()) return r;
  return {std::clamp(around * (1 - window), r.min, r.max), std::clamp(around * (1 + window), r.min, r.max)};
}
}  // namespace

cv::Point2d object_center_px(const TargetModel& model, int view, cv::Point2d match_px, double match_angle_deg) {
  const cv::Point2d off =
      size_t(view) < model.center_offset_px.size() ? model.center_offset_px[size_t(view)] : cv::Point2d();
  return object_center(match_px, match_angle_deg, off);
}

MultiViewTracker::MultiViewTracker(std::vector<geometry::ViewGeometry> views, TrackerOptions options)
    : views_(std::move(views)), opt_(options) {
  if (views_.empty()) throw InputError("tracker: no views");
  if (!(opt_.min_score >= 0 && opt_.min_score <= 100)) throw InputError("tracker: min score must be within 0..100");
  if (!(opt_.window_px > 0) || !(opt_.gate_um > 0) || !(opt_.precision_px > 0))
    throw InputError("tracker: window, gate and precision must be positive");
  if (!(opt_.scale_window >= 0 && opt_.scale_window < 0.5))
    throw InputError("tracker: scale window must be within 0..0.5");
}

void MultiViewTracker::check_model(TargetModel& model) const {
  if (model.per_view.size() != views_.size())
    throw InputError("tracker: target " + model.name + " has models for " + std::to_string(model.per_view.size()) +
                     " views, the rig has " + std::to_string(views_.size()));
  if (model.center_offset_px.empty()) model.center_offset_px.assign(model.per_view.size(), {0, 0});
  if (model.center_offset_px.size() != model.per_view.size())
    throw InputError("tracker: target " + model.name + " has centre offsets for the wrong number of views");
  bool any = false;
  for (const auto& m : model.per_view) {
    if (!m) continue;
    any = true;
    if (!m->options().angles.full_circle())
      throw InputError("tracker: target " + model.name + "'s models must be made for the full angle range");
  }
  if (!any) throw InputError("tracker: target " + model.name + " has no model in any view");
  if (model.min_score && !(*model.min_score >= 0 && *model.min_score <= 100))
    throw InputError("tracker: target " + model.name + "'s min score must be within 0..100");
}

int MultiViewTracker::add_target(TargetModel model, std::optional<cv::Point2d> initial_um, double initial_angle_deg) {
  check_model(model);
  Track t;
  t.model = std::move(model);
  t.state.name = t.model.name;
  t.state.size_um = t.model.size_um;
  if (initial_um) {
    t.x.reset(initial_um->x), t.y.reset(initial_um->y), t.a.reset(initial_angle_deg);
    t.acquired = true;
  }
  tracks_.push_back(std::move(t));
  return int(tracks_.size()) - 1;
}

void MultiViewTracker::hint_where_it_is(int target, double radius_um) {
  if (target < 0 || target >= int(tracks_.size())) throw InputError("tracker: no target " + std::to_string(target));
  const Track& t = tracks_[size_t(target)];
  if (t.acquired) hint(target, {t.x.x, t.y.x}, radius_um, t.a.x);
}

void MultiViewTracker::reacquire(int target, cv::Point2d near_um, double radius_um, std::optional<double> angle_deg) {
  hint(target, near_um, radius_um, angle_deg);
  tracks_[size_t(target)].acquired = false;
}

void MultiViewTracker::replace_model(int target, TargetModel model) {
  if (target < 0 || target >= int(tracks_.size())) throw InputError("tracker: no target " + std::to_string(target));
  check_model(model);
  Track& t = tracks_[size_t(target)];
  t.model = std::move(model);
  t.state.size_um = t.model.size_um;
}

int MultiViewTracker::add_target_near(TargetModel model, cv::Point2d near_um, double radius_um) {
  if (!(radius_um > 0) || !std::isfinite(near_um.x) || !std::isfinite(near_um.y))
    throw InputError("tracker: target " + model.name +
                     ": the acquisition hint needs a finite point and a positive radius");
  const int id = add_target(std::move(model));
  tracks_.back().near_um = near_um;
  tracks_.back().near_radius_um = radius_um;
  return id;
}

void MultiViewTracker::hint(int target, cv::Point2d near_um, double radius_um, std::optional<double> angle_deg) {
  if (target < 0 || target >= int(tracks_.size())) throw InputError("tracker: no target " + std::to_string(target));
  if (!(radius_um > 0) || !std::isfinite(near_um.x) || !std::isfinite(near_um.y))
    throw InputError("tracker: the acquisition hint needs a finite point and a positive radius");
  if (angle_deg && !std::isfinite(*angle_deg)) throw InputError("tracker: the acquisition hint's angle is not finite");
  tracks_[size_t(target)].near_um = near_um;
  tracks_[size_t(target)].near_radius_um = radius_um;
  tracks_[size_t(target)].near_angle_deg = angle_deg;
}

void MultiViewTracker::shift_world(cv::Point2d d) {
  for (auto& t : tracks_) t.x.x += d.x, t.y.x += d.y;
}

int MultiViewTracker::lowest_zoom_view(const Track& t, const std::vector<cv::Mat>& frames) const {
  int best = -1;
  for (int v = 0; v < int(views_.size()); ++v)
    if (t.model.per_view[size_t(v)] && !frames[size_t(v)].empty() &&
        (best < 0 || views_[size_t(v)].zoom < views_[size_t(best)].zoom))
      best = v;
  return best;
}

std::optional<MultiViewTracker::ViewEstimate> MultiViewTracker::measure_view(Track& t, size_t v, const cv::Mat& frame,
                                                                             const Prediction& pr) const {
  const auto& model = t.model.per_view[v];
  if (!model || frame.empty()) return std::nullopt;  // no model, or its camera is down: not searched
  const geometry::ViewGeometry& g = views_[v];
  // The model's turn from its taught pose, and its centre's predicted pixel.
  const double turn = pr.angle_deg - t.model.angle0_deg;
  const match::ScaleRange scales = search_scales(*model, t.scale, opt_.scale_window);
  const double sc = std::clamp(t.scale, scales.min, scales.max);
  const cv::Point2d off = object_center({0, 0}, turn, t.model.center_offset_px[v], sc);
  const cv::Point2d p = g.to_px(pr.um) - off;
  if (!box_fits(g, *model, p, turn, scales.max, opt_.edge_margin_px)) return std::nullopt;
  ViewObservation& o = t.state.views[v];
  o.expected = true;
  const double r = opt_.window_px + 0.5 * pr.speed_um_s * pr.dt / g.um_per_px();
  match::SearchOptions so;
  so.min_score = t.model.min_score.value_or(opt_.min_score);
  so.region = cv::Rect(int(std::floor(p.x - r)), int(std::floor(p.y - r)), int(2 * r) + 2, int(2 * r) + 2) &
              cv::Rect(0, 0, frame.cols, frame.rows);
  if (so.region->area() == 0) return std::nullopt;
  so.angles = {turn - opt_.angle_window_deg, turn + opt_.angle_window_deg};
  so.scales = scales;
  if (!match::region_admits_placement(*model, frame.size(), *so.region, so)) return std::nullopt;
  const auto found = match::find_matches(*model, frame, so);
  if (found.empty()) return std::nullopt;
  const match::Match& m = found[0];
  o.found = true;
  o.px = object_center({m.x, m.y}, m.angle_deg, t.model.center_offset_px[v], m.scale);
  o.angle_deg = g.angle_to_view_deg(t.model.angle0_deg + m.angle_deg);
  o.scale = m.scale;
  o.score = m.score;
  const double sigma_um = opt_.precision_px * g.um_per_px();
  return ViewEstimate{v, g.to_um(o.px), t.model.angle0_deg + m.angle_deg, m.scale, 1.0 / (sigma_um * sigma_um)};
}

void MultiViewTracker::fuse(Track& t, const std::vector<ViewEstimate>& est, const Prediction& pr) const {
  // The largest set of views that agree within the gate (most weight on a
  // tie): a false match in one view cannot pull the others.
  std::vector<size_t> best;
  double best_w = -1;
  for (size_t i = 0; i < est.size(); ++i) {
    std::vector<size_t> set;
    double w = 0;
    for (size_t j = 0; j < est.size(); ++j)
      if (cv::norm(est[j].um - est[i].um) <= opt_.gate_um) set.push_back(j), w += est[j].weight;
    if (set.size() > best.size() || (set.size() == best.size() && w > best_w)) best = set, best_w = w;
  }
  TargetState& s = t.state;
  cv::Point2d sum(0, 0);
  double sw = 0, sc = 0, ss = 0, sl = 0;
  for (size_t j : best) {
    const ViewEstimate& e = est[j];
    sum += e.um * e.weight;
    sw += e.weight;
    sc += e.weight * std::cos(e.angle_deg * kPi / 180), ss += e.weight * std::sin(e.angle_deg * kPi / 180);
    sl += e.weight * std::log(e.scale);
    s.views[e.view].used = true;
  }
  t.scale = std::exp(sl / sw);
  const cv::Point2d fused = sum / sw;
  const double angle = std::atan2(ss, sc) * 180 / kPi;
  if (!t.x.initialised || pr.dt <= 0) {
    t.x.reset(fused.x), t.y.reset(fused.y);
    t.a.reset(angle);
  } else {
    t.x.update(fused.x, pr.dt), t.y.update(fused.y, pr.dt);
    t.a.update(pr.angle_deg + match::wrap_deg(angle - pr.angle_deg), pr.dt);
  }
  t.lost = 0;
  s.tracked = true;
  // Report the measurement; the filter's smoothed state only predicts.
  s.um = fused;
  s.angle_deg = match::wrap_deg(angle);
}

void MultiViewTracker::measure(Track& t, const std::vector<cv::Mat>& frames, double dt, double t_s) {
  const Prediction pr{{t.x.predict(dt), t.y.predict(dt)}, t.a.predict(dt), std::hypot(t.x.v, t.y.v), dt};
  TargetState& s = t.state;
  s.views.assign(views_.size(), ViewObservation{});
  std::vector<ViewEstimate> est;
  for (size_t v = 0; v < views_.size(); ++v)
    if (const auto e = measure_view(t, v, frames[v], pr)) est.push_back(*e);
  if (est.empty()) {
    t.x.coast(dt), t.y.coast(dt), t.a.coast(dt);
    ++t.lost;
    s.tracked = false;
    s.um = {t.x.x, t.y.x};
    s.angle_deg = match::wrap_deg(t.a.x);
  } else {
    fuse(t, est, pr);
  }
  s.lost_frames = t.lost;
  s.scale = t.scale;
  s.velocity_um_s = {t.x.v, t.y.v};
  s.px.clear();
  for (const auto& g : views_) s.px.push_back(g.to_px(s.um));
  t.last_t = t_s;
  if (t.lost > opt_.lost_after_frames) t.acquired = false;
}

bool MultiViewTracker::acquire(Track& t, const std::vector<cv::Mat>& frames, double t_s) {
  const int v = lowest_zoom_view(t, frames);
  if (v < 0) return false;  // every view it has a model for is down
  const match::NccModel& model = *t.model.per_view[size_t(v)];
  match::SearchOptions so;
  so.angles = {-180, 180};
  if (t.near_um && t.near_angle_deg) {  // the model's turn from its taught pose, around the hinted angle
    const double turn = match::wrap_deg(*t.near_angle_deg - t.model.angle0_deg);
    so.angles = {turn - opt_.angle_window_deg, turn + opt_.angle_window_deg};
  }
  so.min_score = t.model.min_score.value_or(opt_.min_score);
  so.max_results = int(tracks_.size()) + 2;
  so.scales = model.options().scales;  // re-acquisition: the model's whole range
  const geometry::ViewGeometry& g = views_[size_t(v)];
  if (t.near_um) {  // search only around the hint
    const cv::Point2d c = g.to_px(*t.near_um);
    const double r = t.near_radius_um / g.um_per_px();
    const cv::Rect want(int(std::floor(c.x - r)), int(std::floor(c.y - r)), int(std::ceil(2 * r)) + 1,
                        int(std::ceil(2 * r)) + 1);
    const cv::Rect in = want & cv::Rect(0, 0, frames[size_t(v)].cols, frames[size_t(v)].rows);
    if (in.area() <= 0) return false;
    so.region = in;
    // A hint so near the edge that the model cannot lie there (a search
    // would refuse the region): nothing to acquire this frame.
    if (!match::region_admits_placement(model, frames[size_t(v)].size(), in, so)) return false;
  }
  const auto found = match::find_matches(model, frames[size_t(v)], so);
  const double clear_um = 0.5 * std::max(t.model.size_um.width, t.model.size_um.height);
  for (const auto& m : found) {
    const cv::Point2d um =
        views_[size_t(v)].to_um(object_center({m.x, m.y}, m.angle_deg, t.model.center_offset_px[size_t(v)], m.scale));
    bool taken = false;
    for (const auto& o : tracks_)
      if (&o != &t && o.acquired && cv::norm(cv::Point2d(o.x.x, o.y.x) - um) < clear_um) taken = true;
    if (taken) continue;
    if (t.near_um && cv::norm(um - *t.near_um) > t.near_radius_um) continue;
    t.near_um.reset();
    t.near_angle_deg.reset();
    t.x = AlphaBeta{}, t.y = AlphaBeta{}, t.a = AlphaBeta{};
    t.x.reset(um.x), t.y.reset(um.y), t.a.reset(t.model.angle0_deg + m.angle_deg);
    t.scale = m.scale;
    t.acquired = true;
    t.lost = 0;
    // Hand-off in the same frame: the higher zooms search around this estimate.
    measure(t, frames, 0.0, t_s);
    return true;
  }
  return false;
}

TrackFrame MultiViewTracker::update(const std::vector<cv::Mat>& frames, double t_s) {
  if (frames.size() != views_.size())
    throw InputError("tracker: " + std::to_string(frames.size()) + " frames for " + std::to_string(views_.size()) +
                     " views");
  // Tracked targets first, so that acquisition can keep clear of them.
  for (auto& t : tracks_)
    if (t.acquired) measure(t, frames, std::max(0.0, t_s - t.last_t), t_s);
  for (auto& t : tracks_)
    if (!t.acquired) {
      if (!acquire(t, frames, t_s)) {
        t.state.tracked = false;
        t.state.views.assign(views_.size(), ViewObservation{});
        ++t.state.lost_frames;
      }
      t.last_t = t_s;
    }
  TrackFrame out;
  out.t_s = t_s;
  for (const auto& t : tracks_) out.targets.push_back(t.state);
  for (size_t i = 0; i < tracks_.size(); ++i)
    for (size_t j = i + 1; j < tracks_.size(); ++j) {
      const TargetState &a = tracks_[i].state, &b = tracks_[j].state;
      TargetDistance d;
      d.a = a.name, d.b = b.name;
      d.um = cv::norm(a.um - b.um);
      for (size_t v = 0; v < views_.size(); ++v) {
        const bool both = v < a.views.size() && v < b.views.size() && a.views[v].found && b.views[v].found;
        d.px.push_back(both ? cv::norm(a.views[v].px - b.views[v].px) : -1.0);
      }
      out.distances.push_back(d);
    }
  return out;
}

}  // namespace multiscope::track
