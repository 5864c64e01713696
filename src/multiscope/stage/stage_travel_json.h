#pragma once
// The one JSON shape of a stage's travel (the rig file's "stage" section,
// `rig show`, a driver's `stage info`):
//   {"x_um": [min, max], "y_um": [min, max], "z_um": [min, max], "max_speed_um_s": v}
#include <nlohmann/json.hpp>
#include <string>

#include "multiscope/stage/stage_travel.h"

namespace multiscope::stage {

nlohmann::json travel_to_json(const StageTravel& t);
// The keys given override `defaults`; min < max per axis, a positive speed.
// Keys other than the four, and `extra_keys`, are InputErrors naming `path`.
StageTravel travel_from_json(const nlohmann::json& j, const std::string& path, const StageTravel& defaults = {},
                             const std::vector<std::string>& extra_keys = {});

}  // namespace multiscope::stage
