#include "multiscope/geometry/view_geometry_json.h"

#include <cmath>
#include <set>

#include "multiscope/common/error.h"

namespace multiscope::geometry {

using nlohmann::json;

json view_to_json(const ViewGeometry& g) {
  const cv::Matx23d& m = g.px_from_um;
  const cv::Size2d fov = g.fov_um();
  return {{"name", g.name},
          {"zoom", g.zoom},
          {"size_px", {g.size_px.width, g.size_px.height}},
          {"um_per_px", g.um_per_px()},
          {"rotation_deg", g.rotation_deg()},
          {"center_px", {g.center_px().x, g.center_px().y}},
          {"px_from_um", {{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}}},
          {"fov_um", {fov.width, fov.height}}};
}

namespace {
[[noreturn]] void bad(const std::string& path, const char* key, const std::string& what) {
  throw InputError(path + "." + key + ": " + what);
}

double number(const json& j, const std::string& path, const char* key) {
  const json& v = j.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>())) bad(path, key, "expected a number");
  return v.get<double>();
}

std::vector<double> numbers(const json& j, const std::string& path, const char* key, size_t n) {
  const json& v = j.at(key);
  if (!v.is_array() || v.size() != n) bad(path, key, "expected " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (const json& e : v) {
    if (!e.is_number() || !std::isfinite(e.get<double>())) bad(path, key, "expected " + std::to_string(n) + " numbers");
    out.push_back(e.get<double>());
  }
  return out;
}

cv::Matx23d affine(const json& j, const std::string& path, const char* key) {
  const json& a = j.at(key);
  if (!a.is_array() || a.size() != 2 || !a[0].is_array() || !a[1].is_array() || a[0].size() != 3 || a[1].size() != 3)
    bad(path, key, "expected [[a, b, c], [d, e, f]] (pixel = A * um + t)");
  cv::Matx23d m;
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 3; ++k) {
      const json& e = a[size_t(i)][size_t(k)];
      if (!e.is_number() || !std::isfinite(e.get<double>())) bad(path, key, "expected numbers");
      m(i, k) = e.get<double>();
    }
  if (!(std::abs(m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0)) > 1e-12)) bad(path, key, "singular (no scale)");
  return m;
}

void read_identity(const json& j, const std::string& path, ViewGeometry& g) {
  if (j.contains("name")) {
    if (!j.at("name").is_string()) bad(path, "name", "expected a string");
    g.name = j.at("name").get<std::string>();
  }
  if (j.contains("zoom")) {
    g.zoom = number(j, path, "zoom");
    if (!(g.zoom > 0)) bad(path, "zoom", "must be positive");
  }
  if (j.contains("size_px")) {
    const auto s = numbers(j, path, "size_px", 2);
    if (s[0] != std::floor(s[0]) || s[1] != std::floor(s[1]) || s[0] < 16 || s[1] < 16 || s[0] > 65536 || s[1] > 65536)
      bad(path, "size_px", "expected two whole numbers of pixels, 16..65536");
    g.size_px = {int(s[0]), int(s[1])};
  }
}
}  // namespace

ViewGeometry view_from_json(const json& j, const std::string& path, const ViewGeometry& defaults) {
  if (!j.is_object()) throw InputError(path + ": expected an object");
  static const std::set<std::string> known{"name",      "zoom",       "size_px", "um_per_px", "rotation_deg",
                                           "center_px", "px_from_um", "affine",  "fov_um"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!known.count(it.key())) throw InputError(path + ": unknown key '" + it.key() + "'");
  ViewGeometry g = defaults;
  read_identity(j, path, g);
  if (j.contains("px_from_um") && j.contains("affine")) bad(path, "affine", "give px_from_um or affine, not both");
  if (j.contains("px_from_um") || j.contains("affine")) {
    g.px_from_um = affine(j, path, j.contains("px_from_um") ? "px_from_um" : "affine");
  } else {
    if (!j.contains("um_per_px")) bad(path, "um_per_px", "missing (or give px_from_um)");
    const double upp = number(j, path, "um_per_px");
    if (!(upp > 0)) bad(path, "um_per_px", "must be positive");
    const double rot = j.contains("rotation_deg") ? number(j, path, "rotation_deg") : 0.0;
    const auto c = j.contains("center_px")
                       ? numbers(j, path, "center_px", 2)
                       : std::vector<double>{(g.size_px.width - 1) / 2.0, (g.size_px.height - 1) / 2.0};
    g = ViewGeometry::from_parameters(g.name, g.zoom, g.size_px, upp, rot, {c[0], c[1]});
  }
  if (j.contains("fov_um")) {
    const auto f = numbers(j, path, "fov_um", 2);
    const cv::Size2d fov = g.fov_um();
    if (std::abs(f[0] - fov.width) > 1e-6 * fov.width || std::abs(f[1] - fov.height) > 1e-6 * fov.height)
      bad(path, "fov_um", "does not agree with the geometry (it is derived: leave it out)");
  }
  return g;
}

}  // namespace multiscope::geometry
