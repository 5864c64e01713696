#include "multiscope/sim/scene.h"

#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::sim {

namespace {

void check(bool ok, const std::string& object, const std::string& what) {
  if (!ok) throw InputError("scene: " + object + ": " + what);
}
bool finite(double v) { return std::isfinite(v); }
bool positive(double v) { return std::isfinite(v) && v > 0; }

}  // namespace

Scene default_scene(uint64_t seed) {
  Scene s;
  s.seed = seed;
  s.parts.push_back(PlacedPart{});
  s.parts.back().spec.seed = seed;
  return s;
}

void validate(const Scene& scene) {
  for (size_t i = 0; i < scene.parts.size(); ++i) {
    const PlacedPart& p = scene.parts[i];
    const PartSpec& s = p.spec;
    const std::string who = "part " + std::to_string(i) + " ('" + s.name + "')";
    check(positive(s.width_um), who, "width_um must be positive");
    check(positive(s.length_um), who, "length_um must be positive");
    check(s.width_um <= 1e5 && s.length_um <= 1e5, who, "sizes above 100 mm");
    check(finite(s.height_um) && s.height_um >= 0 && s.height_um <= 1e5, who, "height_um must be in [0, 100 mm]");
    check(s.lead_height_fraction >= 0 && s.lead_height_fraction <= 1, who, "lead_height_fraction must be in [0, 1]");
    check(finite(s.lead_length_um) && s.lead_length_um >= 0, who, "lead_length_um must be >= 0");
    check(positive(s.lead_width_um), who, "lead_width_um must be positive");
    check(finite(s.lead_pitch_um) && s.lead_pitch_um > s.lead_width_um, who, "lead_pitch_um must exceed lead_width_um");
    check(finite(p.x_um) && finite(p.y_um) && finite(p.angle_deg) && finite(p.z_um), who, "pose must be finite");
  }
  if (scene.gripper) {
    const Gripper& g = *scene.gripper;
    check(finite(g.x_um) && finite(g.y_um) && finite(g.angle_deg), "gripper", "pose must be finite");
    check(finite(g.opening_um) && g.opening_um >= 0, "gripper", "opening_um must be >= 0");
    check(positive(g.jaw_length_um) && g.jaw_length_um <= 1e5, "gripper", "jaw_length_um must be positive");
    check(positive(g.jaw_width_um), "gripper", "jaw_width_um must be positive");
    check(positive(g.tip_width_um) && g.tip_width_um <= g.jaw_width_um, "gripper",
          "tip_width_um must be positive and at most jaw_width_um");
    check(finite(g.z_um), "gripper", "z_um must be finite");
  }
  for (size_t i = 0; i < scene.sites.size(); ++i) {
    const Site& t = scene.sites[i];
    const std::string who = "site " + std::to_string(i) + " ('" + t.name + "')";
    check(!t.name.empty(), who, "needs a name");
    for (size_t k = 0; k < i; ++k) check(scene.sites[k].name != t.name, who, "name used twice");
    check(finite(t.x_um) && finite(t.y_um) && finite(t.angle_deg), who, "pose must be finite");
    check(positive(t.length_um) && positive(t.width_um) && t.length_um <= 1e5 && t.width_um <= 1e5, who,
          "length_um and width_um must be in (0, 100 mm]");
    check(positive(t.line_um) && 2 * t.line_um < std::min(t.length_um, t.width_um), who,
          "line_um must be positive and under half the site's width");
  }
  const Plate& pl = scene.plate;
  check(finite(pl.grey), "plate", "grey must be finite");
  check(finite(pl.contrast_grey) && pl.contrast_grey >= 0, "plate", "contrast_grey must be >= 0");
  check(finite(pl.cached_travel_um) && pl.cached_travel_um >= 0 && pl.cached_travel_um <= 10000, "plate",
        "cached_travel_um must be in [0, 10000]");
}

}  // namespace multiscope::sim
