#pragma once
// The one JSON shape of a view's geometry, written by `rig show`, `calibrate`,
// the operator page's config, the simulator's truth files and (in part) the
// rig file, and read back by the rig file and truth readers:
//   {"name", "zoom", "size_px": [w, h], "um_per_px", "rotation_deg",
//    "center_px": [x, y], "px_from_um": [[a, b, c], [d, e, f]], "fov_um": [w, h]}
// px_from_um holds everything; the parameters are there for people to read
// (and, in a nominal rig file, to edit: there px_from_um is left out).
#include <nlohmann/json.hpp>
#include <string>

#include "multiscope/geometry/view_geometry.h"

namespace multiscope::geometry {

nlohmann::json view_to_json(const ViewGeometry& g);

// A view from that shape. px_from_um (or "affine", the rig file's old name
// for it) when present: exact; else from um_per_px, rotation_deg (default 0)
// and center_px (default the image's centre). name, zoom and size_px where
// the object has them, else `defaults`'s. fov_um, being derived, must agree.
// Unknown keys and bad values are InputErrors naming `path` and the key.
ViewGeometry view_from_json(const nlohmann::json& j, const std::string& path, const ViewGeometry& defaults = {});

}  // namespace multiscope::geometry
