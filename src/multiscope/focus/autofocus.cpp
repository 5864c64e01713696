#include "multiscope/focus/autofocus.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/focus/peak.h"

namespace multiscope::focus {

namespace {

// A z already sampled within this is not taken again.
constexpr double kSameZUm = 0.5;
// Below this spread of the fine view's sharpness (max / min) there is no
// peak to find: sensor noise alone moves Tenengrad by a few per cent.
constexpr double kMinContrast = 1.10;

class Search {
 public:
  Search(FocusIO& io, const std::vector<std::optional<Region>>& regions, const AutofocusOptions& o, AutofocusResult& r)
      : io_(io), regions_(regions), o_(o), r_(r) {
    r_.start_z_um = io.stage->position().z_um;
    lo_ = clamp_to_travel(*io.stage, r_.start_z_um - o.range_um);
    hi_ = clamp_to_travel(*io.stage, r_.start_z_um + o.range_um);
  }

  bool frames_left(int reserve = 1) const { return r_.frames + reserve < o_.max_frames; }

  // Samples at z (clamped to the search range) unless a sample is that near already.
  void sample(double z) {
    z = std::clamp(z, lo_, hi_);
    for (const FocusSample& s : r_.samples)
      if (std::abs(s.z_um - z) < kSameZUm) return;
    if (!frames_left()) return;
    take(z);
  }

  // Captures at z (no reuse), recording the sample; returns its fine-view sharpness.
  double take(double z) {
    r_.time_s += move_z_and_settle(io_, z, o_.move);
    const camera::CameraCapture c = capture(io_);
    ++r_.frames;
    FocusSample s{capture_z_um(c, *io_.stage), score_views(c, regions_, o_.measure)};
    r_.samples.push_back(s);
    return s.sharpness[size_t(fine())];
  }

  // The samples in z order, scored in view v.
  void curve(int v, std::vector<double>& z, std::vector<double>& s) const {
    std::vector<const FocusSample*> p;
    for (const FocusSample& f : r_.samples)
      if (std::isfinite(f.sharpness[size_t(v)])) p.push_back(&f);
    std::sort(p.begin(), p.end(), [](const FocusSample* a, const FocusSample* b) { return a->z_um < b->z_um; });
    z.clear(), s.clear();
    for (const FocusSample* f : p)
      if (z.empty() || f->z_um > z.back()) z.push_back(f->z_um), s.push_back(f->sharpness[size_t(v)]);
  }

  // One pass: samples around `centre` a step apart, stepped on until the best
  // sample of view v has a neighbour within 1.5 steps on each side (or the
  // range ends), then a Gaussian through the best three.
  double bracket(int v, double centre, double step) {
    sample(centre);
    sample(centre - step);
    sample(centre + step);
    std::vector<double> z, s;
    for (;;) {
      curve(v, z, s);
      const size_t b = size_t(std::max_element(s.begin(), s.end()) - s.begin());
      const bool left = b > 0 && z[b] - z[b - 1] <= 1.5 * step,
                 right = b + 1 < z.size() && z[b + 1] - z[b] <= 1.5 * step;
      const size_t before = r_.samples.size();
      if (!left && z[b] > lo_ + kSameZUm) sample(z[b] - step);
      if (r_.samples.size() == before && !right && z[b] < hi_ - kSameZUm) sample(z[b] + step);
      if (r_.samples.size() == before) break;  // bracketed, at the range's end or out of frames
    }
    return interpolate_peak(z, s).position;
  }

  // The final estimate: a least-squares Gaussian through the fine view's
  // samples within two fine steps of z_fine; nothing when the fit fails or
  // puts the peak more than a fine step away.
  std::optional<double> final_fit(double z_fine) const {
    std::vector<double> z, s, zn, sn;
    curve(fine(), z, s);
    for (size_t i = 0; i < z.size(); ++i)
      if (std::abs(z[i] - z_fine) <= 2 * o_.fine_step_um) zn.push_back(z[i]), sn.push_back(s[i]);
    const LogParabola g = fit_log_parabola(zn, sn);
    if (!g.ok || std::abs(g.vertex - z_fine) > o_.fine_step_um) return std::nullopt;
    return g.vertex;
  }

  int fine() const { return o_.fine_view < 0 ? camera_count(io_) - 1 : o_.fine_view; }
  double lo() const { return lo_; }
  double hi() const { return hi_; }

 private:
  FocusIO& io_;
  const std::vector<std::optional<Region>>& regions_;
  const AutofocusOptions& o_;
  AutofocusResult& r_;
  double lo_ = 0, hi_ = 0;
};

void check_options(const FocusIO& io, const std::vector<std::optional<Region>>& regions, const AutofocusOptions& o) {
  check(io);
  const int n = camera_count(io);
  const int fine = o.fine_view < 0 ? n - 1 : o.fine_view;
  if (o.coarse_view < 0 || o.coarse_view >= n || fine < 0 || fine >= n)
    throw InputError("autofocus: the coarse and fine views must be cameras of the set (0.." + std::to_string(n - 1) +
                     ")");
  if (regions.size() != size_t(n))
    throw InputError("autofocus: " + std::to_string(regions.size()) + " regions for " + std::to_string(n) + " cameras");
  if (!regions[size_t(o.coarse_view)] || !regions[size_t(fine)])
    throw InputError("autofocus: the target is not in view " +
                     camera_name(io, regions[size_t(o.coarse_view)] ? fine : o.coarse_view));
  if (!(o.range_um > 0) || !(o.coarse_step_um > 0) || !(o.fine_step_um > 0) || !(o.final_step_um > 0))
    throw InputError("autofocus: range and steps must be positive");
  if (o.max_frames < 6) throw InputError("autofocus: at least 6 frames (3 coarse, 2 fine, 1 at the result)");
}

}  // namespace

AutofocusResult autofocus(FocusIO& io, const std::vector<std::optional<Region>>& regions, const AutofocusOptions& o) {
  check_options(io, regions, o);
  AutofocusResult r;
  Search search(io, regions, o, r);
  r.coarse_z_um = search.bracket(o.coarse_view, r.start_z_um, o.coarse_step_um);
  r.fine_z_um = search.bracket(search.fine(), r.coarse_z_um, o.fine_step_um);
  search.sample(r.fine_z_um - o.final_step_um);
  search.sample(r.fine_z_um + o.final_step_um);
  std::vector<double> z, s;
  search.curve(search.fine(), z, s);
  const double s_max = *std::max_element(s.begin(), s.end()), s_min = *std::min_element(s.begin(), s.end());
  if (!(s_min > 0) || s_max / s_min < kMinContrast) {
    r.reason = "no focus peak: the target's sharpness in view " + camera_name(io, search.fine()) +
               " changes by less than 10 % over the search";
    r.time_s += move_z_and_settle(io, r.start_z_um, o.move);
    r.z_um = r.start_z_um;
    return r;
  }
  // At an end of the search (the range or the z travel) the peak is only
  // believed when the fit puts it there, not beyond.
  const size_t b = size_t(std::max_element(s.begin(), s.end()) - s.begin());
  const bool at_end = b == 0 || b + 1 == s.size();
  const std::optional<double> fit = search.final_fit(r.fine_z_um);
  const double best = fit ? *fit : r.fine_z_um;
  const double zs = std::clamp(best, search.lo(), search.hi());
  if (at_end && (!fit || std::abs(best - zs) > o.final_step_um)) {
    r.sharpness = search.take(z[b]);
    r.z_um = r.samples.back().z_um;
    r.reason = "the sharpness still rises at " + std::to_string(z[b]) +
               " um, the end of the search range or of the z travel: the focus lies at or beyond it";
    return r;
  }
  r.sharpness = search.take(zs);
  r.z_um = r.samples.back().z_um;
  r.succeeded = true;
  return r;
}

}  // namespace multiscope::focus
