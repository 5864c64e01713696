#include "multiscope/stage/stage_travel_json.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::stage {

using nlohmann::json;

json travel_to_json(const StageTravel& t) {
  return {{"x_um", {t.x_min_um, t.x_max_um}},
          {"y_um", {t.y_min_um, t.y_max_um}},
          {"z_um", {t.z_min_um, t.z_max_um}},
          {"max_speed_um_s", t.max_speed_um_s}};
}

namespace {
bool finite_number(const json& v) { return v.is_number() && std::isfinite(v.get<double>()); }

void range(const json& j, const std::string& path, const char* key, double& lo, double& hi) {
  if (!j.contains(key)) return;
  const json& v = j.at(key);
  if (!v.is_array() || v.size() != 2 || !finite_number(v[0]) || !finite_number(v[1]) ||
      !(v[0].get<double>() < v[1].get<double>()))
    throw InputError(path + "." + key + ": expected [min, max] with min < max");
  lo = v[0].get<double>(), hi = v[1].get<double>();
}
}  // namespace

StageTravel travel_from_json(const json& j, const std::string& path, const StageTravel& defaults,
                             const std::vector<std::string>& extra_keys) {
  if (!j.is_object()) throw InputError(path + ": expected an object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const bool ours = k == "x_um" || k == "y_um" || k == "z_um" || k == "max_speed_um_s";
    if (!ours && std::find(extra_keys.begin(), extra_keys.end(), k) == extra_keys.end())
      throw InputError(path + ": unknown key '" + k + "'");
  }
  StageTravel t = defaults;
  range(j, path, "x_um", t.x_min_um, t.x_max_um);
  range(j, path, "y_um", t.y_min_um, t.y_max_um);
  range(j, path, "z_um", t.z_min_um, t.z_max_um);
  if (j.contains("max_speed_um_s")) {
    const json& v = j.at("max_speed_um_s");
    if (!finite_number(v) || !(v.get<double>() > 0)) throw InputError(path + ".max_speed_um_s: must be positive");
    t.max_speed_um_s = v.get<double>();
  }
  return t;
}

}  // namespace multiscope::stage
