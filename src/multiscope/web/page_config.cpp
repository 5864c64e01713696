#include "multiscope/web/page_config.h"

#include "multiscope/common/error.h"

namespace multiscope::web {

nlohmann::json page_config(const rig::RigConfig& rig) {
  if (rig.cameras.empty()) throw InputError("rig " + rig.name + ": no cameras");
  nlohmann::json views = nlohmann::json::array();
  int low = 0, high = 0;
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    const geometry::ViewGeometry& g = rig.cameras[i].geometry;
    views.push_back({{"index", i},
                     {"name", rig.cameras[i].name},
                     {"zoom", g.zoom},
                     {"width_px", g.size_px.width},
                     {"height_px", g.size_px.height},
                     {"um_per_px", g.um_per_px()},
                     {"px_from_um",
                      {{g.px_from_um(0, 0), g.px_from_um(0, 1), g.px_from_um(0, 2)},
                       {g.px_from_um(1, 0), g.px_from_um(1, 1), g.px_from_um(1, 2)}}}});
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
  return {{"rig", rig.name}, {"views", views}, {"low_zoom_view", low}, {"high_zoom_view", high}, {"fields", fields}};
}

}  // namespace multiscope::web
