#pragma once
// The rig configuration: cameras (source, magnification, geometry, filter
// pipeline), stage travel and driver, parts database, network endpoints. Stored as JSON
// (nlohmann-json); the presets `paper` and `realistic` are built in and can be
// written out as files. Unknown keys and bad values are errors naming the key.
#include <string>
#include <vector>

#include "multiscope/geometry/view_geometry.h"
#include "multiscope/stage/stage_travel.h"

namespace multiscope::rig {

struct CameraConfig {
  std::string name;
  // "sim" (camera i of the built-in simulator), "file:PATTERN" (image
  // sequence, printf-style or a single file), "video:PATH", "device:N" (V4L2),
  // "replay:DIR[#CAMERA][@recorded]" (a recording, record/replay_source.h).
  std::string source = "sim";
  geometry::ViewGeometry geometry;
  bool calibrated = false;  // geometry measured by `multiscope calibrate`
  std::string pipeline;     // noise-exclusion pipeline text (docs/filter.md)
};

// CURVE security of the node channels (docs/net.md). Keys are Z85 text (40
// characters); key files hold a pair made by `multiscope keys`. Relative file
// paths in a rig file are relative to the rig file's folder.
struct NetworkSecurity {
  // The stage node's key pair. "" (the presets): the node makes one in its
  // state folder on first start, with one local client key it authorises.
  std::string server_secret_key_file;
  std::string server_public_key;                    // for clients: the node's public key
  std::string client_secret_key_file;               // the pair this rig's clients use
  std::vector<std::string> authorized_client_keys;  // public keys allowed to command
  bool authenticate_telemetry = false;              // telemetry on CURVE too (same keys)
  bool configured() const { return !server_secret_key_file.empty() || !server_public_key.empty(); }
};

// Command endpoints (request/reply) and telemetry endpoints (publish) of the
// nodes; a port "*" binds any free port (the node prints the one it got).
struct NetworkEndpoints {
  std::string vision = "tcp://127.0.0.1:5560";
  std::string stage = "tcp://127.0.0.1:5561";
  std::string operator_node = "tcp://127.0.0.1:5562";
  std::string vision_telemetry = "tcp://127.0.0.1:5570";
  std::string stage_telemetry = "tcp://127.0.0.1:5571";
  // The stage stops a move when its controlling client is silent this long.
  double stage_watchdog_ms = 200;
  NetworkSecurity security;
};

// A place on the plate a part is assembled to: its centre and angle (plate um, degrees counter-clockwise).
struct AssemblySite {
  std::string name;
  double x_um = 0, y_um = 0, angle_deg = 0;
};

struct RigConfig {
  std::string name;
  std::string simulator;  // optics preset the "sim" sources render ("paper", "realistic")
  std::vector<CameraConfig> cameras;
  stage::StageTravel stage;
  // The stage's driver, a stage URI (stage/stage_uri.h): "sim", or a PI GCS
  // or Zaber controller; its travel is `stage`, within the controller's.
  std::string stage_driver = "sim";
  // The gripper's manipulator, which the stage node serves beside the stage:
  // "sim" (the simulated one; the presets) or "none". Its travel is its own
  // (the simulated one's: 2 mm each way in x and y, 3 mm in z, 1 mm/s).
  std::string manipulator_driver = "none";
  stage::StageTravel manipulator{-2000, 2000, -2000, 2000, 0, 3000, 1000};
  // The jaws' world z (their underside, over the plate with the stage's z at 0) with the arm's z at 0:
  // measured by focus (focus/gripper_height.h) and written here. The simulator's mount: -1000.
  double mount_z_origin_um = -1000;
  // The jaws' tips' world xy with the arm at x, y 0 (the simulator's: the origin).
  cv::Point2d mount_origin_um{0, 0};
  // Named target sites on the plate (plate coordinates), for `task assemble --to-site`.
  std::vector<AssemblySite> sites;
  std::string parts_db = "parts.sqlite";
  NetworkEndpoints network;

  // The highest-zoom camera: its centre is the world origin.
  int reference_camera() const;
  // The site of that name; InputError listing the rig's sites when there is none.
  const AssemblySite& site(const std::string& name) const;
};

// "paper" or "realistic" (nominal geometry: the realistic rig's true
// geometry is what `calibrate` measures).
RigConfig rig_preset(const std::string& name);
// A preset name or a JSON file path.
RigConfig load_rig(const std::string& name_or_path);
RigConfig rig_from_json_text(const std::string& text, const std::string& what);
std::string rig_to_json_text(const RigConfig& rig);
void save_rig(const RigConfig& rig, const std::string& path);

}  // namespace multiscope::rig
