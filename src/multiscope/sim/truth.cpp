#include "multiscope/sim/truth.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "multiscope/common/error.h"
#include "multiscope/geometry/view_geometry_json.h"
#include "multiscope/sim/shapes.h"

namespace multiscope::sim {

using nlohmann::json;

namespace {

double wrap_deg(double a) {  // to (-180, 180]
  a = std::fmod(a, 360.0);
  if (a <= -180) a += 360;
  if (a > 180) a -= 360;
  return a;
}

// Does a convex polygon overlap the box with positive area? Separating axes:
// the box's two, then the polygon's edge normals.
bool overlaps(const Polygon& p, double x0, double y0, double x1, double y1) {
  constexpr double eps = 1e-9;
  double px0 = 1e300, py0 = 1e300, px1 = -1e300, py1 = -1e300;
  for (const auto& q : p)
    px0 = std::min(px0, q.x), py0 = std::min(py0, q.y), px1 = std::max(px1, q.x), py1 = std::max(py1, q.y);
  if (px1 <= x0 + eps || px0 >= x1 - eps || py1 <= y0 + eps || py0 >= y1 - eps) return false;
  const cv::Point2d box[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (size_t i = 0, n = p.size(); i < n; ++i) {
    const cv::Point2d a = p[i], b = p[(i + 1) % n], nrm(b.y - a.y, a.x - b.x);
    double pmin = 1e300, pmax = -1e300, bmin = 1e300, bmax = -1e300;
    for (const auto& q : p) pmin = std::min(pmin, nrm.dot(q - a)), pmax = std::max(pmax, nrm.dot(q - a));
    for (const auto& q : box) bmin = std::min(bmin, nrm.dot(q - a)), bmax = std::max(bmax, nrm.dot(q - a));
    const double tol = eps * std::max(1.0, cv::norm(nrm));
    if (bmax <= pmin + tol || bmin >= pmax - tol) return false;
  }
  return true;
}

Visibility visibility(const ObjectShape& shape, const cv::Matx23d& px_from_local, cv::Size size) {
  const double x0 = -0.5, y0 = -0.5, x1 = size.width - 0.5, y1 = size.height - 0.5;
  bool all_inside = true, any_overlap = false;
  for (const Polygon& piece : shape.silhouette) {
    Polygon q;
    for (const auto& p : piece) {
      q.push_back(apply(px_from_local, p));
      all_inside = all_inside && q.back().x >= x0 && q.back().x <= x1 && q.back().y >= y0 && q.back().y <= y1;
    }
    any_overlap = any_overlap || overlaps(q, x0, y0, x1, y1);
  }
  if (all_inside) return Visibility::full;
  return any_overlap ? Visibility::partial : Visibility::none;
}

ObjectTruth object_truth(const std::vector<geometry::ViewGeometry>& views, const ObjectShape& shape,
                         cv::Point2d world_um, double angle_deg) {
  ObjectTruth o;
  o.world_um = world_um;
  o.angle_deg = wrap_deg(angle_deg);
  o.size_um = shape.size_um;
  o.height_um = shape.z_um;
  const cv::Matx23d world = world_from_local(world_um, angle_deg);
  for (const geometry::ViewGeometry& v : views) {
    ViewTruth t;
    t.view = v.name;
    t.center_px = v.to_px(world_um);
    t.angle_deg = wrap_deg(v.angle_to_view_deg(angle_deg));
    const double upp = v.um_per_px();
    t.size_px = {shape.size_um.width / upp, shape.size_um.height / upp};
    t.visibility = visibility(shape, compose(v.px_from_um, world), v.size_px);
    o.views.push_back(t);
  }
  return o;
}

json xy(cv::Point2d p) { return json::array({p.x, p.y}); }
json wh(cv::Size2d s) { return json::array({s.width, s.height}); }

const json& field(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key)) throw InputError(std::string("truth JSON: missing '") + key + "'");
  return j.at(key);
}
double number(const json& j, const char* key) {
  const json& v = field(j, key);
  if (!v.is_number()) throw InputError(std::string("truth JSON: '") + key + "' must be a number");
  return v.get<double>();
}
cv::Point2d point(const json& j, const char* key) {
  const json& v = field(j, key);
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
    throw InputError(std::string("truth JSON: '") + key + "' must be [x, y]");
  return {v[0].get<double>(), v[1].get<double>()};
}
std::string text(const json& j, const char* key) {
  const json& v = field(j, key);
  if (!v.is_string()) throw InputError(std::string("truth JSON: '") + key + "' must be a string");
  return v.get<std::string>();
}
const json& array(const json& j, const char* key) {
  const json& v = field(j, key);
  if (!v.is_array()) throw InputError(std::string("truth JSON: '") + key + "' must be an array");
  return v;
}

}  // namespace

std::string to_string(Visibility v) {
  switch (v) {
    case Visibility::full:
      return "full";
    case Visibility::partial:
      return "partial";
    case Visibility::none:
      break;
  }
  return "none";
}

Visibility visibility_from_string(const std::string& s) {
  if (s == "full") return Visibility::full;
  if (s == "partial") return Visibility::partial;
  if (s == "none") return Visibility::none;
  throw InputError("truth JSON: visibility '" + s + "' (expected full, partial or none)");
}

namespace {
// The object's surfaces: base_z_um is the world height its surfaces' z are
// counted from, plate_z_um the plate's.
std::vector<SurfaceTruth> surfaces_truth(const OpticsPreset& optics, const ObjectShape& shape, double base_z_um,
                                         double plate_z_um) {
  std::vector<SurfaceTruth> out;
  for (const Surface& f : shape.surfaces) {
    SurfaceTruth st;
    st.name = f.name;
    st.z_um = base_z_um + f.z_um;
    st.height_um = st.z_um - plate_z_um;
    for (const CameraOptics& c : optics.cameras) st.blur_px.push_back(c.defocus_sigma_px(st.z_um));
    out.push_back(std::move(st));
  }
  return out;
}
}  // namespace

FrameTruth frame_truth(const OpticsPreset& optics, const Scene& scene, cv::Point3d stage_um, uint64_t frame_index) {
  FrameTruth t;
  t.frame_index = frame_index;
  t.stage_um = {stage_um.x, stage_um.y};
  t.stage_z_um = stage_um.z;
  t.plate_z_um = 0.0 - stage_um.z;  // (not -z: no -0 for z = 0)
  for (const CameraOptics& c : optics.cameras) {
    t.views.push_back(c.truth);
    t.focus_z_um.push_back(c.focus_z_um);
    t.depth_of_field_um.push_back(c.depth_of_field_um);
  }
  const std::vector<geometry::ViewGeometry>& views = t.views;
  for (size_t i = 0; i < scene.parts.size(); ++i) {
    const PlacedPart& p = scene.parts[i];
    const cv::Point2d plate(p.x_um, p.y_um);
    const ObjectShape shape = part_shape(p.spec);
    ObjectTruth o = object_truth(views, shape, plate + t.stage_um, p.angle_deg);
    o.kind = "part", o.name = p.spec.name, o.index = int(i), o.plate_um = plate;
    o.surfaces = surfaces_truth(optics, shape, t.plate_z_um + p.z_um, t.plate_z_um);
    t.objects.push_back(std::move(o));
  }
  if (scene.gripper) {
    const Gripper& g = *scene.gripper;
    const ObjectShape shape = gripper_shape(g);
    ObjectTruth o = object_truth(views, shape, {g.x_um, g.y_um}, g.angle_deg);
    o.kind = "gripper", o.name = "gripper", o.index = 0, o.plate_um = o.world_um, o.opening_um = g.opening_um;
    for (size_t v = 0; v < views.size(); ++v) o.views[v].opening_px = g.opening_um / views[v].um_per_px();
    o.surfaces = surfaces_truth(optics, shape, g.z_um, t.plate_z_um);
    t.objects.push_back(std::move(o));
  }
  for (size_t i = 0; i < scene.sites.size(); ++i) {
    const Site& s = scene.sites[i];
    const cv::Point2d plate(s.x_um, s.y_um);
    const ObjectShape shape = site_shape(s);
    ObjectTruth o = object_truth(views, shape, plate + t.stage_um, s.angle_deg);
    o.kind = "site", o.name = s.name, o.index = int(i), o.plate_um = plate;
    o.surfaces = surfaces_truth(optics, shape, t.plate_z_um, t.plate_z_um);
    t.objects.push_back(std::move(o));
  }
  return t;
}

void to_json(json& j, const FrameTruth& t) {
  json views = json::array();
  for (const geometry::ViewGeometry& v : t.views) views.push_back(geometry::view_to_json(v));
  json objects = json::array();
  for (const ObjectTruth& o : t.objects) {
    json per_view = json::array();
    for (const ViewTruth& v : o.views) {
      json jv = {{"view", v.view},
                 {"center_px", xy(v.center_px)},
                 {"angle_deg", v.angle_deg},
                 {"size_px", wh(v.size_px)},
                 {"visibility", to_string(v.visibility)}};
      if (o.kind == "gripper") jv["opening_px"] = v.opening_px;
      per_view.push_back(std::move(jv));
    }
    json jo = {{"kind", o.kind},
               {"name", o.name},
               {"index", o.index},
               {"plate_um", xy(o.plate_um)},
               {"world_um", xy(o.world_um)},
               {"angle_deg", o.angle_deg},
               {"size_um", wh(o.size_um)},
               {"height_um", o.height_um},
               {"views", std::move(per_view)}};
    if (o.kind == "gripper") jo["opening_um"] = o.opening_um;
    json surfaces = json::array();
    for (const SurfaceTruth& f : o.surfaces)
      surfaces.push_back({{"name", f.name}, {"height_um", f.height_um}, {"z_um", f.z_um}, {"blur_px", f.blur_px}});
    jo["surfaces"] = std::move(surfaces);
    objects.push_back(std::move(jo));
  }
  // An infinite depth of field (no defocus) is null.
  json dof = json::array();
  for (double d : t.depth_of_field_um) dof.push_back(std::isfinite(d) ? json(d) : json(nullptr));
  j = {{"format", "multiscope-sim-truth"}, {"version", 1},
       {"frame", t.frame_index},           {"stage_um", xy(t.stage_um)},
       {"stage_z_um", t.stage_z_um},       {"plate_z_um", t.plate_z_um},
       {"focus_z_um", t.focus_z_um},       {"depth_of_field_um", std::move(dof)},
       {"views", std::move(views)},        {"objects", std::move(objects)}};
}

void from_json(const json& j, FrameTruth& t) {
  if (text(j, "format") != "multiscope-sim-truth" || number(j, "version") != 1)
    throw InputError("truth JSON: not a multiscope-sim-truth version 1 object");
  t = FrameTruth{};
  const json& frame = field(j, "frame");
  if (!frame.is_number_unsigned()) throw InputError("truth JSON: 'frame' must be a non-negative integer");
  t.frame_index = frame.get<uint64_t>();
  t.stage_um = point(j, "stage_um");
  // Focus fields came with the simulator in z; a truth without them was at z = 0.
  if (j.contains("stage_z_um")) t.stage_z_um = number(j, "stage_z_um");
  t.plate_z_um = j.contains("plate_z_um") ? number(j, "plate_z_um") : -t.stage_z_um;
  if (j.contains("focus_z_um"))
    for (const json& f : array(j, "focus_z_um")) {
      if (!f.is_number()) throw InputError("truth JSON: 'focus_z_um' must hold numbers");
      t.focus_z_um.push_back(f.get<double>());
    }
  if (j.contains("depth_of_field_um"))
    for (const json& f : array(j, "depth_of_field_um")) {
      if (!f.is_number() && !f.is_null()) throw InputError("truth JSON: 'depth_of_field_um' must hold numbers or null");
      t.depth_of_field_um.push_back(f.is_null() ? std::numeric_limits<double>::infinity() : f.get<double>());
    }
  const json& views = array(j, "views");
  for (size_t i = 0; i < views.size(); ++i)
    t.views.push_back(geometry::view_from_json(views[i], "truth JSON: views[" + std::to_string(i) + "]"));
  for (const json& jo : array(j, "objects")) {
    ObjectTruth o;
    o.kind = text(jo, "kind");
    o.name = text(jo, "name");
    o.index = int(number(jo, "index"));
    o.plate_um = point(jo, "plate_um");
    o.world_um = point(jo, "world_um");
    o.angle_deg = number(jo, "angle_deg");
    const cv::Point2d s = point(jo, "size_um");
    o.size_um = {s.x, s.y};
    o.height_um = number(jo, "height_um");
    if (jo.contains("opening_um")) o.opening_um = number(jo, "opening_um");
    for (const json& jv : array(jo, "views")) {
      ViewTruth v;
      v.view = text(jv, "view");
      v.center_px = point(jv, "center_px");
      v.angle_deg = number(jv, "angle_deg");
      const cv::Point2d sp = point(jv, "size_px");
      v.size_px = {sp.x, sp.y};
      if (jv.contains("opening_px")) v.opening_px = number(jv, "opening_px");
      v.visibility = visibility_from_string(text(jv, "visibility"));
      o.views.push_back(v);
    }
    if (jo.contains("surfaces"))
      for (const json& jf : array(jo, "surfaces")) {
        SurfaceTruth f;
        f.name = text(jf, "name");
        f.height_um = number(jf, "height_um");
        f.z_um = number(jf, "z_um");
        for (const json& b : array(jf, "blur_px")) {
          if (!b.is_number()) throw InputError("truth JSON: surface '" + f.name + "': 'blur_px' must hold numbers");
          f.blur_px.push_back(b.get<double>());
        }
        o.surfaces.push_back(std::move(f));
      }
    t.objects.push_back(std::move(o));
  }
}

}  // namespace multiscope::sim
