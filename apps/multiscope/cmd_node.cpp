// multiscope node stage: the stage node as its own process. The node itself
// is multiscope::nodes::StageNode; this shell reads the rig, the keys and the
// signals, prints the endpoints and runs it until SIGINT or SIGTERM.
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "experiments/demo_part.h"
#include "multiscope/common/error.h"
#include "multiscope/net/curve_keys.h"
#include "multiscope/nodes/endpoints.h"
#include "multiscope/nodes/node_security.h"
#include "multiscope/nodes/operator_node.h"
#include "multiscope/nodes/stage_node.h"
#include "multiscope/nodes/vision_node.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/sim_camera.h"
#include "pose_text.h"
#include "sim_stage_world.h"
#include "stop_signals.h"

namespace multiscope::cli {

namespace {

struct NodeArgs {
  std::string rig = "paper", state_dir = ".multiscope/stage";
  std::vector<std::string> place{"700,450,15"};
  uint64_t seed = 1;
  double publish_hz = 50;
  bool json = false, gripper = false;
};

sim::Scene sim_scene(const std::vector<std::string>& place, uint64_t seed,
                     const std::vector<rig::AssemblySite>& sites = {});

// Where the simulated arm parks: the jaws' tips at (1200, -1950) um in the world, clear of the parts
// placed by default and seen by the low zoom, with their underside 650 um over the plate.
constexpr double kParkX = 1200, kParkY = -1950, kParkHeight = 650;

void run_stage_node(const NodeArgs& a) {
  const rig::RigConfig r = rig::load_rig(a.rig);
  const nodes::ServerSecurity sec = nodes::server_security(r.network.security, a.state_dir);
  nodes::StageNodeOptions o;
  o.command_endpoint = r.network.stage;
  o.telemetry_endpoint = r.network.stage_telemetry;
  o.curve = true;
  o.security = sec;
  o.travel = r.stage;
  o.stage_driver = r.stage_driver;
  if (r.manipulator_driver != "none") o.manipulator_driver = r.manipulator_driver;
  o.manipulator_travel = r.manipulator;
  if (a.gripper) {
    if (r.manipulator_driver != "sim" || r.stage_driver != "sim")
      throw InputError("--gripper: the simulated gripper needs the rig's simulated stage and manipulator");
    const sim::GripperMount mount;
    o.manipulator_start =
        stage::StagePosition{kParkX - mount.origin_um.x, kParkY - mount.origin_um.y, kParkHeight - mount.z_origin_um};
    o.world = gripping_stage_world(sim_scene(a.place, a.seed, r.sites), mount);
  }
  o.watchdog_ms = r.network.stage_watchdog_ms;
  o.publish_hz = a.publish_hz;
  o.state_dir = a.state_dir;
  o.log = [](const std::string& line) { std::fprintf(stderr, "stage node: %s\n", line.c_str()); };
  const std::atomic<bool>& stop = install_stop_signals();
  nodes::StageNode node(o);
  const auto p = node.position();
  if (a.json) {
    std::cout << nlohmann::json{{"node", "stage"},
                                {"commands", node.command_endpoint()},
                                {"telemetry", node.telemetry_endpoint()},
                                {"curve", true},
                                {"curve_available", net::curve_available()},
                                {"authenticate_telemetry", sec.authenticate_telemetry},
                                {"server_public_key", sec.server_keys.public_z85},
                                {"authorised_clients", sec.authorised_client_keys.size()},
                                {"keys", sec.source},
                                {"watchdog_ms", o.watchdog_ms},
                                {"publish_hz", o.publish_hz},
                                {"state_dir", o.state_dir},
                                {"position_um", {p.x_um, p.y_um, p.z_um}},
                                {"manipulator", r.manipulator_driver},
                                {"gripper", a.gripper}}
                     .dump()
              << std::endl;
  } else {
    std::printf(
        "stage node (rig %s)\n  commands  %s  (CURVE, %zu authorised client key%s; keys %s)\n"
        "  telemetry %s  (%s, %.0f Hz)\n  server public key %s\n  watchdog %.0f ms, state %s, "
        "position (%.2f, %.2f, %.2f) um\n",
        r.name.c_str(), node.command_endpoint().c_str(), sec.authorised_client_keys.size(),
        sec.authorised_client_keys.size() == 1 ? "" : "s", sec.source.c_str(), node.telemetry_endpoint().c_str(),
        sec.authenticate_telemetry ? "CURVE" : "open", o.publish_hz, sec.server_keys.public_z85.c_str(), o.watchdog_ms,
        o.state_dir.c_str(), p.x_um, p.y_um, p.z_um);
    std::fflush(stdout);
  }
  node.run(stop);
  std::fprintf(stderr, "stage node: stopped by a signal\n");
}

struct VisionArgs {
  std::string rig = "paper", state_dir = ".multiscope/vision", stage_state = ".multiscope/stage";
  std::string stage, stage_telemetry, db, record;
  std::vector<std::string> place{"700,450,15"};
  double fps = 30;
  uint64_t seed = 1;
  bool json = false, gripper = false;
};

// The stage node as a client of this rig sees it (keys, endpoints).
net::RequestClientOptions stage_client(const rig::RigConfig& r, const nodes::ClientSecurity& keys,
                                       const std::string& endpoint, const std::string& name) {
  net::RequestClientOptions o;
  o.endpoint = nodes::local_connect_endpoint(endpoint.empty() ? r.network.stage : endpoint);
  o.client_name = name;
  o.curve = true;
  o.client_keys = keys.client_keys;
  o.server_public_z85 = keys.server_public_z85;
  // Retries for ten seconds: long enough to ride out a restart of the stage node.
  o.timeout = std::chrono::milliseconds(500);
  o.attempts = 20;
  return o;
}

// The simulator's scene: the ICs of --place on the plate.
sim::Scene sim_scene(const std::vector<std::string>& place, uint64_t seed,
                     const std::vector<rig::AssemblySite>& sites) {
  sim::Scene scene = sim::default_scene(seed);
  scene.parts.clear();
  // The rig's sites printed on the plate as marked spots, a cross small enough for the part's body to hide.
  // (A socket's outline runs under the jaws' plate bands as they lower the part into it, which the jaws'
  // models do not match through.)
  for (const rig::AssemblySite& t : sites) {
    sim::Site s;
    s.name = t.name, s.x_um = t.x_um, s.y_um = t.y_um, s.angle_deg = t.angle_deg;
    s.socket = false, s.length_um = 300;
    scene.sites.push_back(s);
  }
  for (const auto& text : place) {
    const cv::Point3d pose = parse_pose_text(text, "--place");
    sim::PlacedPart p;
    p.spec.seed = seed;  // the IC of the default scene: the demo part's model fits it
    p.x_um = pose.x, p.y_um = pose.y, p.angle_deg = pose.z;
    scene.parts.push_back(p);
  }
  return scene;
}

// The vision node's cameras. A rig whose cameras are the simulator's gets
// the ICs of --place on the plate, and a fresh parts database gets the demo
// part taught from the simulator first (as `multiscope parts init` does).
nodes::OpenCamerasFn vision_cameras(const rig::RigConfig& r, const VisionArgs& a, const std::string& parts_db,
                                    std::shared_ptr<RenderedWorld>& world) {
  const bool simulated =
      std::any_of(r.cameras.begin(), r.cameras.end(), [](const rig::CameraConfig& c) { return c.source == "sim"; });
  if (a.gripper && !simulated) throw InputError("--gripper: the simulated gripper needs the rig's simulated cameras");
  if (!simulated) return [r](stage::StagePositionFn) { return rig::open_rig_cameras(r); };
  sim::Scene scene = sim_scene(a.place, a.seed, a.gripper ? r.sites : std::vector<rig::AssemblySite>{});
  const sim::OpticsPreset optics = sim::optics_preset(r.simulator);
  db::PartsDb parts = db::PartsDb::open(parts_db);
  if (experiments::ensure_demo_part(parts, r, sim::MicroscopeSimulator(optics, sim::default_scene(a.seed))))
    std::fprintf(stderr, "vision node: taught the demo part %s into %s\n", experiments::kDemoPartName,
                 parts_db.c_str());
  if (a.gripper) {
    // The gripper parked until the stage node's world says where it is.
    sim::Gripper g;
    g.x_um = kParkX, g.y_um = kParkY, g.z_um = kParkHeight;
    scene.gripper = g;
    world = std::make_shared<RenderedWorld>(sim::MicroscopeSimulator(optics, scene));
    return [r, world](stage::StagePositionFn stage) {
      return rig::open_rig_cameras(r, sim::camera_sources([world] { return world->simulator(); }, std::move(stage), 1));
    };
  }
  const sim::MicroscopeSimulator simulator(optics, scene);
  // Frame 1 first, as the node counts its frames.
  return [r, simulator](stage::StagePositionFn stage) {
    return rig::open_rig_cameras(r, sim::camera_sources(simulator, std::move(stage), 1));
  };
}

// On the simulator: where the stage's z brings the top of the part nearest
// the one seen into the high zoom's focal plane (FrameTruth: a surface at
// world height h is in focus in view v with the stage's z at h - focus_z_um[v]).
nodes::FocusTruthFn focus_truth(const rig::RigConfig& r, const VisionArgs& a) {
  const bool simulated =
      std::any_of(r.cameras.begin(), r.cameras.end(), [](const rig::CameraConfig& c) { return c.source == "sim"; });
  if (!simulated) return {};
  sim::Scene scene = sim_scene(a.place, a.seed);
  const sim::MicroscopeSimulator simulator(sim::optics_preset(r.simulator), scene);
  const size_t high = size_t(r.reference_camera());
  return [simulator, high](stage::StagePosition at, cv::Point2d part_um) -> std::optional<double> {
    const sim::FrameTruth t = simulator.truth(cv::Point3d(at.x_um, at.y_um, 0));
    std::optional<double> z;
    double nearest = 1e300;
    for (const sim::ObjectTruth& o : t.objects)
      for (const sim::SurfaceTruth& f : o.surfaces)
        if (o.kind == "part" && f.name == "top" && cv::norm(o.world_um - part_um) < nearest)
          nearest = cv::norm(o.world_um - part_um), z = f.z_um - t.focus_z_um.at(high);
    return z;
  };
}

void run_vision_node(const VisionArgs& a) {
  const rig::RigConfig r = rig::load_rig_or_replay(a.rig);
  // Clients' keys first: with the presets they exist once the stage node has started.
  const nodes::ClientSecurity keys = nodes::client_security(r.network.security, a.stage_state);
  const nodes::ServerSecurity sec = nodes::server_security(r.network.security, a.stage_state);
  nodes::VisionNodeOptions o;
  o.rig = r;
  o.parts_db = a.db.empty() ? r.parts_db : a.db;
  std::shared_ptr<RenderedWorld> world;
  o.open_cameras = vision_cameras(r, a, o.parts_db, world);
  if (world) o.on_world = [world](const net::pb::SimWorld& w) { world->apply(w); };
  if (a.gripper) {
    std::fprintf(stderr, "vision node: teaching the simulated gripper's jaws\n");
    o.assembly = simulated_assembly_setup(a.rig, r, a.seed);
  }
  o.focus_truth = focus_truth(r, a);
  o.command_endpoint = r.network.vision;
  o.telemetry_endpoint = r.network.vision_telemetry;
  o.curve = true;
  o.security = sec;
  o.stage = stage_client(r, keys, a.stage, "vision");
  o.stage_telemetry.endpoint =
      nodes::local_connect_endpoint(a.stage_telemetry.empty() ? r.network.stage_telemetry : a.stage_telemetry);
  o.stage_telemetry.curve = sec.authenticate_telemetry;
  o.stage_telemetry.client_keys = keys.client_keys;
  o.stage_telemetry.server_public_z85 = keys.server_public_z85;
  o.frame_rate_hz = a.fps;
  o.state_dir = a.state_dir;
  o.log = [](const std::string& line) { std::fprintf(stderr, "vision node: %s\n", line.c_str()); };
  if (!a.record.empty()) {
    std::signal(SIGXFSZ, SIG_IGN);  // a file-size limit is a failure the node reports, not a signal that kills it
    o.recorder = std::make_shared<record::Recorder>(rig::recording_options(r, a.record));
  }
  const std::atomic<bool>& stop = install_stop_signals();
  nodes::VisionNode node(o);
  if (a.json) {
    std::cout << nlohmann::json{{"node", "vision"},
                                {"commands", node.command_endpoint()},
                                {"telemetry", node.telemetry_endpoint()},
                                {"curve", true},
                                {"server_public_key", sec.server_keys.public_z85},
                                {"stage", o.stage.endpoint},
                                {"stage_telemetry", o.stage_telemetry.endpoint},
                                {"cameras", node.cameras()},
                                {"frame_rate_hz", o.frame_rate_hz},
                                {"parts_db", o.parts_db},
                                {"state_dir", o.state_dir}}
                     .dump()
              << std::endl;
  } else {
    std::printf(
        "vision node (rig %s, %zu cameras at %.0f Hz)\n  commands  %s  (CURVE)\n  telemetry %s  (%s)\n"
        "  stage     %s, telemetry %s\n  parts     %s\n",
        r.name.c_str(), node.cameras(), o.frame_rate_hz, node.command_endpoint().c_str(),
        node.telemetry_endpoint().c_str(), sec.authenticate_telemetry ? "CURVE" : "open", o.stage.endpoint.c_str(),
        o.stage_telemetry.endpoint.c_str(), o.parts_db.c_str());
    std::fflush(stdout);
  }
  node.run(stop);
  std::fprintf(stderr, "vision node: stopped by a signal\n");
  if (o.recorder) {
    const record::RecorderStats s = o.recorder->close();  // RuntimeFailure (exit 1) when recording failed
    std::fprintf(stderr, "vision node: recorded %llu frame sets (%llu dropped), %llu events, %.1f MB into %s\n",
                 (unsigned long long)(s.captures - s.captures_dropped), (unsigned long long)s.captures_dropped,
                 (unsigned long long)s.events, s.bytes / 1e6, a.record.c_str());
  }
}

struct OperatorArgs {
  std::string rig = "paper", stage_state = ".multiscope/stage", stage, vision, master = "idle";
  double scale_um_per_mm = 100, input_timeout_ms = 0;  // 0: 100 ms, 250 ms for the page's master
  bool json = false;
};

std::unique_ptr<nodes::MasterDevice> make_master(const std::string& spec, const nodes::OperatorNodeOptions& o) {
  if (spec == "keyboard") return std::make_unique<nodes::KeyboardMaster>();
  if (spec == "page") {  // the operator page's gamepad, relayed by the web node
    nodes::RelayedMasterLimits limits;
    limits.arm = bool(o.arm_travel);
    limits.max_scale_um_s = std::max(o.travel.max_speed_um_s, o.arm_travel ? o.arm_travel->max_speed_um_s : 0.0);
    return std::make_unique<nodes::RelayedMaster>(limits);
  }
  // A master that never says anything: the operator never moves the stage.
  if (spec == "idle") return std::make_unique<nodes::ScriptedMaster>(std::vector<nodes::ScriptSegment>{}, "idle");
  if (spec.rfind("script:", 0) == 0) {
    const std::string file = spec.substr(7);
    std::ifstream f(file);
    if (!f) throw InputError("--master " + spec + ": cannot read " + file);
    std::stringstream ss;
    ss << f.rdbuf();
    return std::make_unique<nodes::ScriptedMaster>(nodes::parse_master_script(ss.str(), file), file);
  }
  throw InputError("--master " + spec + ": not idle, keyboard, page or script:FILE");
}

void run_operator_node(const OperatorArgs& a) {
  const rig::RigConfig r = rig::load_rig(a.rig);
  const nodes::ClientSecurity keys = nodes::client_security(r.network.security, a.stage_state);
  const nodes::ServerSecurity sec = nodes::server_security(r.network.security, a.stage_state);
  nodes::OperatorNodeOptions o;
  o.command_endpoint = r.network.operator_node;
  o.curve = true;
  o.security = sec;
  o.stage = stage_client(r, keys, a.stage, "operator");
  // A teleoperation loop cannot wait ten seconds for an answer.
  o.stage.timeout = std::chrono::milliseconds(300);
  o.stage.attempts = 3;
  if (a.vision != "none") {
    net::RequestClientOptions v = o.stage;
    v.endpoint = nodes::local_connect_endpoint(a.vision.empty() ? r.network.vision : a.vision);
    v.timeout = std::chrono::milliseconds(3000);  // a take-over waits for the task to stop the stage
    o.vision = v;
  }
  o.travel = r.stage;
  if (r.manipulator_driver != "none") o.arm_travel = r.manipulator;
  o.scale_um_per_mm = a.scale_um_per_mm;
  // The page's samples cross the browser's timers and two network hops.
  o.input_timeout_ms = a.input_timeout_ms > 0 ? a.input_timeout_ms : (a.master == "page" ? 250 : 100);
  o.log = [](const std::string& line) { std::fprintf(stderr, "operator node: %s\n", line.c_str()); };
  const bool json = a.json;
  o.on_event = [json](const std::string& ev, const std::string& detail) {
    if (json)
      std::cout << nlohmann::json{{"event", ev}, {"detail", detail}}.dump() << std::endl;
    else
      std::cout << ev << (detail.empty() ? "" : ": " + detail) << std::endl;
  };
  const std::atomic<bool>& stop = install_stop_signals();
  auto master = make_master(a.master, o);
  const std::string master_name = master->describe();
  nodes::OperatorNode node(o, std::move(master));
  if (json) {
    std::cout << nlohmann::json{{"node", "operator"},
                                {"commands", node.command_endpoint()},
                                {"curve", true},
                                {"stage", o.stage.endpoint},
                                {"vision", o.vision ? o.vision->endpoint : ""},
                                {"master", master_name},
                                {"scale_um_per_mm", o.scale_um_per_mm},
                                {"input_timeout_ms", o.input_timeout_ms}}
                     .dump()
              << std::endl;
  } else {
    std::printf(
        "operator node (%s)\n  commands  %s  (CURVE, status)\n  stage     %s\n  vision    %s\n"
        "  scale %.0f um/mm, dead-man after %.0f ms without input\n",
        master_name.c_str(), node.command_endpoint().c_str(), o.stage.endpoint.c_str(),
        o.vision ? o.vision->endpoint.c_str() : "none", o.scale_um_per_mm, o.input_timeout_ms);
    if (a.master == "keyboard")
      std::printf("  keys: t take over, arrows/wasd move (r/f z), space stop, h hand back, q quit\n");
    std::fflush(stdout);
  }
  node.run(stop);
  std::fprintf(stderr, "operator node: stopped\n");
}
}  // namespace

void add_node_command(CLI::App& app) {
  auto a = std::make_shared<NodeArgs>();
  CLI::App* c = app.add_subcommand("node", "Run one node of the distributed system (docs/net.md)");
  c->require_subcommand(1);
  CLI::App* s = c->add_subcommand("stage", "The stage node: moves, limits, position telemetry, watchdog");
  s->add_option("--rig", a->rig, "paper, realistic or a rig JSON file (default paper)");
  s->add_option("--state", a->state_dir,
                "Folder for the node's keys, recent replies and stage position (default .multiscope/stage)");
  s->add_option("--publish-hz", a->publish_hz, "Position telemetry rate (default 50)")->check(CLI::Range(1.0, 1000.0));
  s->add_flag("--gripper", a->gripper,
              "Simulator: the gripper on the simulated manipulator, gripping the ICs of --place (run the vision node "
              "with --gripper too)");
  s->add_option("--place", a->place, "Simulator: an IC at x,y,angle on the plate (repeatable; default 700,450,15)");
  s->add_option("--seed", a->seed, "Simulator: plate, noise and IC marking seed (default 1)");
  s->add_flag("--json", a->json, "Print the endpoints as one JSON object");
  s->callback([a] { run_stage_node(*a); });

  auto v = std::make_shared<VisionArgs>();
  CLI::App* vc = c->add_subcommand("vision", "The vision node: cameras, pipelines, tracking, frames, selective FOV");
  vc->add_option("--rig", v->rig, "paper, realistic, a rig JSON file or replay:DIR[@recorded] (default paper)");
  vc->add_option("--state", v->state_dir, "Folder for the node's recent replies (default .multiscope/vision)");
  vc->add_option("--stage-state", v->stage_state,
                 "The stage node's state folder, where a rig without keys finds them (default .multiscope/stage)");
  vc->add_option("--stage", v->stage, "The stage node's command endpoint (default: the rig's)");
  vc->add_option("--stage-telemetry", v->stage_telemetry, "The stage node's telemetry endpoint (default: the rig's)");
  vc->add_option("--db", v->db, "Parts database (default: the rig's parts_db)");
  vc->add_option("--fps", v->fps, "Camera rate (default 30)")->check(CLI::Range(0.1, 1000.0));
  vc->add_option("--place", v->place, "Simulator: an IC at x,y,angle on the plate (repeatable; default 700,450,15)");
  vc->add_option("--seed", v->seed, "Simulator: plate, noise and IC marking seed (default 1)");
  vc->add_flag("--gripper", v->gripper,
               "Simulator: render the gripper and the parts where the stage node's simulated world says (run the "
               "stage node with --gripper too)");
  vc->add_option("--record", v->record, "Record the cameras, tracking and events into this directory (docs/record.md)");
  vc->add_flag("--json", v->json, "Print the endpoints as one JSON object");
  vc->callback([v] { run_vision_node(*v); });

  auto op = std::make_shared<OperatorArgs>();
  CLI::App* oc = c->add_subcommand("operator", "The operator node: teleoperation from a master device, take-over");
  oc->add_option("--rig", op->rig, "paper, realistic or a rig JSON file (default paper)");
  oc->add_option("--stage-state", op->stage_state,
                 "The stage node's state folder, where a rig without keys finds them (default .multiscope/stage)");
  oc->add_option("--stage", op->stage, "The stage node's command endpoint (default: the rig's)");
  oc->add_option("--vision", op->vision,
                 "The vision node's command endpoint (default: the rig's; none: no vision node)");
  oc->add_option("--master", op->master,
                 "idle, keyboard, page (the operator page's gamepad, through the web node) or script:FILE (a JSON "
                 "script, docs/net.md; default idle)");
  oc->add_option("--scale", op->scale_um_per_mm, "Motion scaling: stage um per stylus mm (default 100)")
      ->check(CLI::PositiveNumber);
  oc->add_option("--input-timeout-ms", op->input_timeout_ms,
                 "Dead-man: stop after this long without input (default 100; 250 with --master page)")
      ->check(CLI::PositiveNumber);
  oc->add_flag("--json", op->json, "Print the endpoints and then each event as one JSON object per line");
  oc->callback([op] { run_operator_node(*op); });
}

}  // namespace multiscope::cli
