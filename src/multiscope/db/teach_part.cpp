#include "multiscope/db/teach_part.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "multiscope/common/error.h"
#include "multiscope/match/ncc_model.h"
#include "multiscope/track/teach.h"

namespace multiscope::db {

namespace {

// World um as a "view" whose pixels are micrometres, to reuse map_rotated_rect.
geometry::ViewGeometry world_view() {
  geometry::ViewGeometry w;
  w.name = "world";
  return w;
}

std::string png(const cv::Mat& image) {
  std::vector<uchar> buf;
  if (!cv::imencode(".png", image, buf)) throw InputError("parts database: cannot encode an image as PNG");
  return std::string(buf.begin(), buf.end());
}

std::string describe(const cv::RotatedRect& r) {
  std::ostringstream s;
  s << "centre (" << r.center.x << ", " << r.center.y << "), " << r.size.width << " x " << r.size.height
    << " px, angle " << -r.angle << " deg";
  return s.str();
}

bool same_zoom(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(a, b); }

}  // namespace

cv::RotatedRect parse_roi(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  const std::string bad = "--roi '" + text + "': expected x,y,w,h or x,y,w,h,angle_deg";
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      throw InputError(bad);
    }
    while (used < item.size() && std::isspace((unsigned char)item[used])) ++used;
    if (used != item.size() || !std::isfinite(x)) throw InputError(bad);
    v.push_back(x);
  }
  if (!text.empty() && text.back() == ',') throw InputError(bad);
  if (v.size() != 4 && v.size() != 5) throw InputError(bad);
  if (!(v[2] > 0 && v[3] > 0)) throw InputError("--roi '" + text + "': width and height must be positive");
  const double angle_ccw = v.size() == 5 ? v[4] : 0.0;
  return cv::RotatedRect(cv::Point2f(float(v[0] + (v[2] - 1) / 2), float(v[1] + (v[3] - 1) / 2)),
                         cv::Size2f(float(v[2]), float(v[3])), float(-angle_ccw));
}

cv::RotatedRect region_px_to_um(const geometry::ViewGeometry& view, const cv::RotatedRect& region_px) {
  return geometry::map_rotated_rect(view, world_view(), region_px);
}

cv::RotatedRect region_um_to_px(const geometry::ViewGeometry& view, const cv::RotatedRect& region_um) {
  return geometry::map_rotated_rect(world_view(), view, region_um);
}

TaughtModels teach_from_region_um(const std::string& name, const std::vector<cv::Mat>& frames,
                                  const std::vector<geometry::ViewGeometry>& views, const cv::RotatedRect& region_um,
                                  cv::Size2d size_um, match::ScaleRange scales) {
  if (frames.size() != views.size())
    throw InputError("teach " + name + ": " + std::to_string(frames.size()) + " frames for " +
                     std::to_string(views.size()) + " views");
  for (size_t v = 0; v < views.size(); ++v) {
    if (frames[v].empty()) throw InputError("teach " + name + ": the frame of view " + views[v].name + " is empty");
    if (frames[v].size() != views[v].size_px)
      throw InputError("teach " + name + ": the frame of view " + views[v].name + " is " +
                       std::to_string(frames[v].cols) + "x" + std::to_string(frames[v].rows) + ", the view is " +
                       std::to_string(views[v].size_px.width) + "x" + std::to_string(views[v].size_px.height));
    for (size_t w = 0; w < v; ++w)
      if (same_zoom(views[v].zoom, views[w].zoom))
        throw InputError("teach " + name + ": views " + views[w].name + " and " + views[v].name +
                         " have the same zoom; the database keeps one model per magnification");
  }
  const track::TargetModel t = track::teach_target(name, frames, views, region_um, size_um, 12, {}, scales);
  TaughtModels out;
  out.angle_deg = t.angle0_deg;
  for (size_t v = 0; v < views.size(); ++v) {
    if (!t.per_view[v]) continue;
    const match::NccModel& m = *t.per_view[v];
    ViewModel vm;
    vm.view_index = int(v);
    vm.view_name = views[v].name;
    vm.zoom = views[v].zoom;
    vm.model_file = m.serialize();
    vm.source_png = png(frames[v]);
    vm.mask_png = png(m.mask());
    vm.model_size_px = {m.width(), m.height()};
    vm.region_px = region_um_to_px(views[v], region_um);
    vm.center_offset_px = t.center_offset_px[v];
    out.views.push_back(std::move(vm));
  }
  std::sort(out.views.begin(), out.views.end(), [](const ViewModel& a, const ViewModel& b) { return a.zoom < b.zoom; });
  return out;
}

TaughtModels teach_from_view(const std::string& name, const std::vector<cv::Mat>& frames,
                             const std::vector<geometry::ViewGeometry>& views, int view,
                             const cv::RotatedRect& region_px, cv::Size2d size_um, match::ScaleRange scales) {
  if (view < 0 || size_t(view) >= views.size())
    throw InputError("--view " + std::to_string(view) + ": the rig has views 0.." + std::to_string(views.size() - 1));
  const geometry::ViewGeometry& g = views[size_t(view)];
  if (!(region_px.size.width >= 1 && region_px.size.height >= 1) || !std::isfinite(region_px.center.x) ||
      !std::isfinite(region_px.center.y) || !std::isfinite(region_px.angle))
    throw InputError("teach " + name + ": ROI (" + describe(region_px) + ") must be finite and at least 1 px a side");
  cv::Point2f corners[4];
  region_px.points(corners);
  for (const cv::Point2f& c : corners)
    if (!g.contains(c))
      throw InputError("teach " + name + ": ROI (" + describe(region_px) + ") lies outside view " + g.name + " (" +
                       std::to_string(g.size_px.width) + "x" + std::to_string(g.size_px.height) + ")");
  return teach_from_region_um(name, frames, views, region_px_to_um(g, region_px), size_um, scales);
}

track::TargetModel to_target_model(const Part& part, const std::vector<geometry::ViewGeometry>& views) {
  if (!part.models || part.models->views.empty())
    throw InputError("part '" + part.name + "': not taught yet (multiscope parts teach)");
  track::TargetModel t;
  t.name = part.name;
  t.size_um = part.size_um;
  t.angle0_deg = part.models->angle_deg;
  t.per_view.resize(views.size());
  t.center_offset_px.assign(views.size(), {0, 0});
  bool any = false;
  for (size_t v = 0; v < views.size(); ++v)
    for (const ViewModel& m : part.models->views) {
      if (!same_zoom(m.zoom, views[v].zoom)) continue;
      t.per_view[v] = match::NccModel::deserialize(m.model_file,
                                                   "part '" + part.name + "' model at zoom " + std::to_string(m.zoom));
      t.center_offset_px[v] = m.center_offset_px;
      any = true;
      break;
    }
  if (!any) {
    std::string have, want;
    for (const ViewModel& m : part.models->views) have += (have.empty() ? "" : ", ") + cv::format("%g", m.zoom);
    for (const auto& g : views) want += (want.empty() ? "" : ", ") + cv::format("%g", g.zoom);
    throw InputError("part '" + part.name + "': models at zoom " + have + " fit no view of the rig (zoom " + want +
                     ")");
  }
  return t;
}

}  // namespace multiscope::db
