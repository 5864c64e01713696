#include "multiscope/rig/rig_config.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "multiscope/camera/aravis_uri.h"
#include "multiscope/common/error.h"
#include "multiscope/common/z85_key.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/geometry/view_geometry_json.h"
#include "multiscope/stage/stage_travel_json.h"
#include "multiscope/stage/stage_uri.h"

namespace multiscope::rig {

namespace {
using nlohmann::json;
constexpr const char* kFormat = "multiscope-rig";
constexpr int kVersion = 1;
// The paper: 1000 um of stage travel is 69.5 px at zoom 1.0.
constexpr double kPaperUmPerPxAtZoom1 = 14.39;

// Reads one JSON object, checking every key against the allowed set and every
// value's type, so that a typo or a bad value is named instead of ignored.
class Reader {
 public:
  Reader(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) fail("expected an object");
  }
  void allow(std::initializer_list<const char*> keys) {
    std::set<std::string> ok(keys.begin(), keys.end());
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!ok.count(it.key())) throw InputError(path_ + ": unknown key '" + it.key() + "'");
  }
  bool has(const char* k) const { return j_.contains(k); }
  const json& at(const char* k) const {
    if (!j_.contains(k)) throw InputError(path_ + "." + k + ": missing");
    return j_.at(k);
  }
  double number(const char* k) const {
    const json& v = at(k);
    if (!v.is_number() || !std::isfinite(v.get<double>())) throw InputError(key(k) + ": expected a number");
    return v.get<double>();
  }
  double number_or(const char* k, double d) const { return has(k) ? number(k) : d; }
  std::string text(const char* k) const {
    const json& v = at(k);
    if (!v.is_string()) throw InputError(key(k) + ": expected a string");
    return v.get<std::string>();
  }
  std::string text_or(const char* k, const std::string& d) const { return has(k) ? text(k) : d; }
  bool flag_or(const char* k, bool d) const {
    if (!has(k)) return d;
    if (!at(k).is_boolean()) throw InputError(key(k) + ": expected true or false");
    return at(k).get<bool>();
  }
  std::vector<double> numbers(const char* k, size_t n) const {
    const json& v = at(k);
    if (!v.is_array() || v.size() != n) throw InputError(key(k) + ": expected " + std::to_string(n) + " numbers");
    std::vector<double> out;
    for (const json& e : v) {
      if (!e.is_number() || !std::isfinite(e.get<double>()))
        throw InputError(key(k) + ": expected " + std::to_string(n) + " numbers");
      out.push_back(e.get<double>());
    }
    return out;
  }
  std::string key(const char* k) const { return path_ + "." + k; }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(path_ + ": " + what); }

 private:
  const json& j_;
  std::string path_;
};

CameraConfig camera_from_json(const json& j, const std::string& path) {
  Reader r(j, path);
  r.allow({"name", "source", "zoom", "size_px", "geometry", "pipeline", "calibrated"});
  CameraConfig c;
  c.name = r.text("name");
  c.source = r.text_or("source", "sim");
  const bool known = c.source == "sim" || c.source.rfind("file:", 0) == 0 || c.source.rfind("video:", 0) == 0 ||
                     c.source.rfind("device:", 0) == 0 || c.source.rfind("aravis:", 0) == 0 ||
                     c.source.rfind("replay:", 0) == 0;
  if (!known)
    throw InputError(
        r.key("source") + ": '" + c.source +
        "' is not sim, file:PATTERN, video:PATH, device:N, aravis:DEVICE_ID[?options] or replay:DIR[#CAMERA]");
  // A GenICam source's options are checked here, before any camera is asked.
  if (c.source.rfind("aravis:", 0) == 0) {
    try {
      camera::parse_aravis_uri(c.source);
    } catch (const InputError& e) {
      throw InputError(r.key("source") + ": " + e.what());
    }
  }
  const double zoom = r.number("zoom");
  if (!(zoom > 0)) throw InputError(r.key("zoom") + ": must be positive");
  const auto size = r.numbers("size_px", 2);
  if (size[0] < 16 || size[1] < 16 || size[0] > 65536 || size[1] > 65536 || size[0] != std::floor(size[0]) ||
      size[1] != std::floor(size[1]))
    throw InputError(r.key("size_px") + ": expected two whole numbers of pixels, 16..65536");
  c.pipeline = r.text_or("pipeline", "");
  try {
    filter::Pipeline::parse(c.pipeline, filter::FftPlanning::estimate);
  } catch (const InputError& e) {
    throw InputError(r.key("pipeline") + ": " + e.what());
  }
  c.calibrated = r.flag_or("calibrated", false);
  // The view's own shape (geometry/view_geometry_json.h), less what the
  // camera says itself (name, zoom, size_px).
  Reader g(r.at("geometry"), r.key("geometry"));
  g.allow({"px_from_um", "affine", "um_per_px", "rotation_deg", "center_px"});
  geometry::ViewGeometry nominal;
  nominal.name = c.name, nominal.zoom = zoom, nominal.size_px = {int(size[0]), int(size[1])};
  c.geometry = geometry::view_from_json(r.at("geometry"), r.key("geometry"), nominal);
  return c;
}

json camera_to_json(const CameraConfig& c) {
  const geometry::ViewGeometry& g = c.geometry;
  // A nominal view as parameters a person can edit; a calibrated one exactly.
  const json view = geometry::view_to_json(g);
  json geometry = {
      {"um_per_px", view["um_per_px"]}, {"rotation_deg", view["rotation_deg"]}, {"center_px", view["center_px"]}};
  if (c.calibrated) geometry["px_from_um"] = view["px_from_um"];
  json j = {{"name", c.name},
            {"source", c.source},
            {"zoom", g.zoom},
            {"size_px", {g.size_px.width, g.size_px.height}},
            {"geometry", geometry},
            {"pipeline", c.pipeline},
            {"calibrated", c.calibrated}};
  return j;
}
// A ZeroMQ endpoint: tcp://HOST:PORT (PORT may be *), ipc://PATH or inproc://NAME.
std::string endpoint_at(const Reader& r, const char* k, const std::string& d) {
  const std::string e = r.text_or(k, d);
  const bool tcp = e.rfind("tcp://", 0) == 0 && e.find(':', 6) != std::string::npos && e.back() != ':';
  if (!tcp && !(e.rfind("ipc://", 0) == 0 && e.size() > 6) && !(e.rfind("inproc://", 0) == 0 && e.size() > 9))
    throw InputError(r.key(k) + ": '" + e + "' is not tcp://HOST:PORT, ipc://PATH or inproc://NAME");
  return e;
}

NetworkSecurity security_from_json(const json& j, const std::string& path) {
  Reader r(j, path);
  r.allow({"server_secret_key_file", "server_public_key", "client_secret_key_file", "authorized_client_keys",
           "authenticate_telemetry"});
  NetworkSecurity s;
  s.server_secret_key_file = r.text_or("server_secret_key_file", "");
  s.server_public_key = r.text_or("server_public_key", "");
  if (!s.server_public_key.empty() && !is_z85_key(s.server_public_key))
    throw InputError(r.key("server_public_key") + ": expected a CURVE key of 40 Z85 characters");
  s.client_secret_key_file = r.text_or("client_secret_key_file", "");
  if (r.has("authorized_client_keys")) {
    const json& keys = r.at("authorized_client_keys");
    if (!keys.is_array()) throw InputError(r.key("authorized_client_keys") + ": expected a list of public keys");
    for (size_t i = 0; i < keys.size(); ++i) {
      if (!keys[i].is_string() || !is_z85_key(keys[i].get<std::string>()))
        throw InputError(r.key("authorized_client_keys") + "[" + std::to_string(i) +
                         "]: expected a CURVE public key of 40 Z85 characters");
      s.authorized_client_keys.push_back(keys[i].get<std::string>());
    }
  }
  s.authenticate_telemetry = r.flag_or("authenticate_telemetry", false);
  if (!s.server_secret_key_file.empty() && s.authorized_client_keys.empty())
    throw InputError(r.key("authorized_client_keys") + ": a node with a key needs at least one authorised client");
  return s;
}

NetworkEndpoints network_from_json(const json& j, const std::string& path) {
  Reader n(j, path);
  n.allow({"vision", "stage", "operator", "vision_telemetry", "stage_telemetry", "stage_watchdog_ms", "security"});
  NetworkEndpoints e;
  e.vision = endpoint_at(n, "vision", e.vision);
  e.stage = endpoint_at(n, "stage", e.stage);
  e.operator_node = endpoint_at(n, "operator", e.operator_node);
  e.vision_telemetry = endpoint_at(n, "vision_telemetry", e.vision_telemetry);
  e.stage_telemetry = endpoint_at(n, "stage_telemetry", e.stage_telemetry);
  e.stage_watchdog_ms = n.number_or("stage_watchdog_ms", e.stage_watchdog_ms);
  if (!(e.stage_watchdog_ms >= 10 && e.stage_watchdog_ms <= 60000))
    throw InputError(n.key("stage_watchdog_ms") + ": expected 10 .. 60000 ms");
  if (n.has("security")) e.security = security_from_json(n.at("security"), n.key("security"));
  return e;
}

json network_to_json(const NetworkEndpoints& n) {
  json j = {{"vision", n.vision},
            {"stage", n.stage},
            {"operator", n.operator_node},
            {"vision_telemetry", n.vision_telemetry},
            {"stage_telemetry", n.stage_telemetry},
            {"stage_watchdog_ms", n.stage_watchdog_ms}};
  const NetworkSecurity& s = n.security;
  if (s.configured() || !s.client_secret_key_file.empty() || !s.authorized_client_keys.empty() ||
      s.authenticate_telemetry)
    j["security"] = {{"server_secret_key_file", s.server_secret_key_file},
                     {"server_public_key", s.server_public_key},
                     {"client_secret_key_file", s.client_secret_key_file},
                     {"authorized_client_keys", s.authorized_client_keys},
                     {"authenticate_telemetry", s.authenticate_telemetry}};
  return j;
}
std::vector<AssemblySite> sites_from_json(const json& j, const std::string& what) {
  if (!j.is_array()) throw InputError(what + ": expected a list");
  std::vector<AssemblySite> sites;
  for (size_t i = 0; i < j.size(); ++i) {
    Reader t(j[i], what + "[" + std::to_string(i) + "]");
    t.allow({"name", "x_um", "y_um", "angle_deg"});
    AssemblySite s{t.text("name"), t.number("x_um"), t.number("y_um"), t.number_or("angle_deg", 0)};
    if (s.name.empty()) throw InputError(t.key("name") + ": empty");
    for (const AssemblySite& o : sites)
      if (o.name == s.name) throw InputError(t.key("name") + ": '" + s.name + "' is used twice");
    sites.push_back(s);
  }
  return sites;
}
}  // namespace

int RigConfig::reference_camera() const {
  int best = 0;
  for (int i = 1; i < int(cameras.size()); ++i)
    if (cameras[size_t(i)].geometry.zoom > cameras[size_t(best)].geometry.zoom) best = i;
  return best;
}

const AssemblySite& RigConfig::site(const std::string& site_name) const {
  std::string known;
  for (const AssemblySite& t : sites) {
    if (t.name == site_name) return t;
    known += (known.empty() ? "" : ", ") + t.name;
  }
  throw InputError("site '" + site_name + "': the rig " + (known.empty() ? "has no sites" : "has " + known));
}

RigConfig rig_preset(const std::string& name) {
  if (name != "paper" && name != "realistic")
    throw InputError("rig: unknown preset '" + name + "' (use paper, realistic or a JSON file)");
  RigConfig rig;
  rig.name = name;
  rig.simulator = name;
  rig.manipulator_driver = "sim";
  // Two sockets printed on the plate, left and right of its centre, one turned a quarter.
  rig.sites = {{"socket-A", -1500, 600, 0}, {"socket-B", 1500, -600, 90}};
  // The paper's black and white references (§3.1): black 30; white 0 (none),
  // 150 and 110 for the three cameras, for the realistic preset.
  const struct {
    const char* name;
    double zoom;
    const char* pipeline;
  } cams[] = {{"low", 1.0, "levels:black=30"},
              {"mid", 1.5, "levels:black=30,white=150"},
              {"high", 3.0, "levels:black=30,white=110"}};
  for (const auto& c : cams) {
    CameraConfig cc;
    cc.name = c.name;
    cc.source = "sim";
    cc.geometry = geometry::ViewGeometry::from_parameters(c.name, c.zoom, {640, 480}, kPaperUmPerPxAtZoom1 / c.zoom,
                                                          0.0, {319.5, 239.5});
    // The paper rig's cameras are ideal and alike: nothing to correct. The
    // realistic rig's differ in brightness as the paper's did (its optics
    // are set so that the paper's references fit) and add periodic and
    // sensor noise, which the notch and the opening remove. The notch leaves
    // the parts' own periodic detail (leads in focus) alone: spread=.
    cc.pipeline = name == "paper" ? "" : std::string(c.pipeline) + "|notch:auto,spread=0.6|open:3";
    rig.cameras.push_back(cc);
  }
  return rig;
}

RigConfig rig_from_json_text(const std::string& text, const std::string& what) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw InputError(what + ": not valid JSON");
  Reader r(j, what);
  r.allow(
      {"format", "version", "name", "simulator", "cameras", "stage", "manipulator", "sites", "parts_db", "network"});
  if (r.text("format") != kFormat) throw InputError(what + ".format: expected '" + std::string(kFormat) + "'");
  if (r.number("version") != kVersion)
    throw InputError(what + ".version: " + r.at("version").dump() + " is not supported (this build reads " +
                     std::to_string(kVersion) + ")");
  RigConfig rig;
  rig.name = r.text_or("name", "");
  rig.simulator = r.text_or("simulator", "");
  if (!rig.simulator.empty() && rig.simulator != "paper" && rig.simulator != "realistic")
    throw InputError(r.key("simulator") + ": unknown optics preset '" + rig.simulator + "'");
  const json& cams = r.at("cameras");
  if (!cams.is_array() || cams.empty()) throw InputError(r.key("cameras") + ": expected a non-empty list");
  for (size_t i = 0; i < cams.size(); ++i)
    rig.cameras.push_back(camera_from_json(cams[i], what + ".cameras[" + std::to_string(i) + "]"));
  for (const auto& c : rig.cameras)
    if (c.source == "sim" && rig.simulator.empty())
      throw InputError(what + ".simulator: cameras with source 'sim' need an optics preset");
  if (r.has("stage")) {
    Reader s(r.at("stage"), r.key("stage"));
    rig.stage = stage::travel_from_json(r.at("stage"), r.key("stage"), rig.stage, {"driver"});
    rig.stage_driver = s.text_or("driver", rig.stage_driver);
    try {
      stage::parse_stage_uri(rig.stage_driver);
    } catch (const InputError& e) {
      throw InputError(s.key("driver") + ": " + e.what());
    }
  }
  if (r.has("manipulator")) {
    Reader m(r.at("manipulator"), r.key("manipulator"));
    rig.manipulator = stage::travel_from_json(r.at("manipulator"), r.key("manipulator"), rig.manipulator,
                                              {"driver", "mount_z_origin_um", "mount_x_um", "mount_y_um"});
    rig.manipulator_driver = m.text_or("driver", rig.manipulator_driver);
    rig.mount_z_origin_um = m.number_or("mount_z_origin_um", rig.mount_z_origin_um);
    rig.mount_origin_um = {m.number_or("mount_x_um", 0), m.number_or("mount_y_um", 0)};
    if (rig.manipulator_driver != "sim" && rig.manipulator_driver != "none")
      throw InputError(m.key("driver") + ": unknown manipulator driver '" + rig.manipulator_driver +
                       "' (use sim or none)");
  }
  if (r.has("sites")) rig.sites = sites_from_json(r.at("sites"), r.key("sites"));
  rig.parts_db = r.text_or("parts_db", rig.parts_db);
  if (r.has("network")) rig.network = network_from_json(r.at("network"), r.key("network"));
  return rig;
}

std::string rig_to_json_text(const RigConfig& rig) {
  json cams = json::array();
  for (const auto& c : rig.cameras) cams.push_back(camera_to_json(c));
  json stage = stage::travel_to_json(rig.stage);
  stage["driver"] = rig.stage_driver;
  json manipulator = stage::travel_to_json(rig.manipulator);
  manipulator["driver"] = rig.manipulator_driver;
  manipulator["mount_z_origin_um"] = rig.mount_z_origin_um;
  manipulator["mount_x_um"] = rig.mount_origin_um.x;
  manipulator["mount_y_um"] = rig.mount_origin_um.y;
  json sites = json::array();
  for (const AssemblySite& t : rig.sites)
    sites.push_back({{"name", t.name}, {"x_um", t.x_um}, {"y_um", t.y_um}, {"angle_deg", t.angle_deg}});
  json j = {{"format", kFormat},
            {"version", kVersion},
            {"name", rig.name},
            {"simulator", rig.simulator},
            {"cameras", cams},
            {"stage", stage},
            {"manipulator", manipulator},
            {"sites", sites},
            {"parts_db", rig.parts_db},
            {"network", network_to_json(rig.network)}};
  return j.dump(2) + "\n";
}

RigConfig load_rig(const std::string& spec) {
  if (spec == "paper" || spec == "realistic") return rig_preset(spec);
  std::error_code ec;
  if (!std::filesystem::exists(spec, ec))
    throw InputError("rig: '" + spec + "' is neither a preset (paper, realistic) nor an existing file");
  std::ifstream f(spec, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  RigConfig rig = rig_from_json_text(ss.str(), spec);
  // Key files named in a rig file are found beside it, wherever it is run from.
  const std::filesystem::path folder = std::filesystem::absolute(spec).parent_path();
  for (std::string* p : {&rig.network.security.server_secret_key_file, &rig.network.security.client_secret_key_file})
    if (!p->empty() && std::filesystem::path(*p).is_relative()) *p = (folder / *p).lexically_normal().string();
  return rig;
}

void save_rig(const RigConfig& rig, const std::string& path) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open for writing");
  f << rig_to_json_text(rig);
  if (!f) throw RuntimeFailure(path + ": write failed");
}

}  // namespace multiscope::rig
