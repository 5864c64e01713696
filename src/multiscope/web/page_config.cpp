#include "multiscope/web/page_config.h"

#include "multiscope/common/error.h"
#include "multiscope/geometry/view_geometry_json.h"

namespace multiscope::web {

nlohmann::json page_config(const rig::RigConfig& rig) {
  if (rig.cameras.empty()) throw InputError("rig " + rig.name + ": no cameras");
  nlohmann::json views = nlohmann::json::array();
  int low = 0, high = 0;
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    const geometry::ViewGeometry& g = rig.cameras[i].geometry;
    nlohmann::json v = geometry::view_to_json(g);
    v["index"] = i;
    v["name"] = rig.cameras[i].name;
    views.push_back(std::move(v));
    if (g.zoom < rig.cameras[std::size_t(low)].geometry.zoom) low = int(i);
    if (g.zoom > rig.cameras[std::size_t(high)].geometry.zoom) high = int(i);
  }
  nlohmann::json fields = nlohmann::json::array();
  for (std::size_t in = 0; in < rig.cameras.size(); ++in) {
    const geometry::ViewGeometry& outer = rig.cameras[in].geometry;
    for (std::size_t of = 0; of < rig.cameras.size(); ++of) {
      const geometry::ViewGeometry& inner = rig.cameras[of].geometry;
      if (inner.zoom <= outer.zoom) continue;
      nlohmann::json corners = nlohmann::json::array();
      for (const cv::Point2d& um : inner.fov_corners_um()) {
        const cv::Point2d px = outer.to_px(um);
        corners.push_back({px.x, px.y});
      }
      fields.push_back({{"in_view", in}, {"of_view", of}, {"name", rig.cameras[of].name}, {"corners_px", corners}});
    }
  }
  nlohmann::json sites = nlohmann::json::array();
  for (const rig::AssemblySite& t : rig.sites)
    sites.push_back({{"name", t.name}, {"x_um", t.x_um}, {"y_um", t.y_um}, {"angle_deg", t.angle_deg}});
  return {{"rig", rig.name},
          {"views", views},
          {"low_zoom_view", low},
          {"high_zoom_view", high},
          {"fields", fields},
          {"sites", sites},
          {"manipulator", rig.manipulator_driver != "none"},
          {"max_speed_um_s", rig.stage.max_speed_um_s}};
}

}  // namespace multiscope::web
