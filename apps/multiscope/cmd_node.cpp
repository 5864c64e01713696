// multiscope node stage: the stage node as its own process. The node itself
// is multiscope::nodes::StageNode; this shell reads the rig, the keys and the
// signals, prints the endpoints and runs it until SIGINT or SIGTERM.
#include <csignal>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "multiscope/net/curve_keys.h"
#include "multiscope/nodes/node_security.h"
#include "multiscope/nodes/stage_node.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::cli {

namespace {
// Set by the signal handler only; the node loop looks at it every turn.
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop = true; }

void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking poll returns at once
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

struct NodeArgs {
  std::string rig = "paper", state_dir = ".multiscope/stage";
  double publish_hz = 50;
  bool json = false;
};

void run_stage_node(const NodeArgs& a) {
  const rig::RigConfig r = rig::load_rig(a.rig);
  const nodes::ServerSecurity sec = nodes::server_security(r.network.security, a.state_dir);
  nodes::StageNodeOptions o;
  o.command_endpoint = r.network.stage;
  o.telemetry_endpoint = r.network.stage_telemetry;
  o.curve = true;
  o.server_keys = sec.server_keys;
  o.authorised_client_keys = sec.authorised_client_keys;
  o.authenticate_telemetry = sec.authenticate_telemetry;
  o.travel = r.stage;
  o.watchdog_ms = r.network.stage_watchdog_ms;
  o.publish_hz = a.publish_hz;
  o.state_dir = a.state_dir;
  o.log = [](const std::string& line) { std::fprintf(stderr, "stage node: %s\n", line.c_str()); };
  install_stop_signals();
  nodes::StageNode node(o);
  const auto p = node.position();
  if (a.json) {
    std::cout << nlohmann::json{{"node", "stage"},
                                {"commands", node.command_endpoint()},
                                {"telemetry", node.telemetry_endpoint()},
                                {"curve", true},
                                {"curve_available", net::curve_available()},
                                {"authenticate_telemetry", o.authenticate_telemetry},
                                {"server_public_key", o.server_keys.public_z85},
                                {"authorised_clients", o.authorised_client_keys.size()},
                                {"keys", sec.source},
                                {"watchdog_ms", o.watchdog_ms},
                                {"publish_hz", o.publish_hz},
                                {"state_dir", o.state_dir},
                                {"position_um", {p.x_um, p.y_um, p.z_um}}}
                     .dump()
              << std::endl;
  } else {
    std::printf("stage node (rig %s)\n  commands  %s  (CURVE, %zu authorised client key%s; keys %s)\n"
                "  telemetry %s  (%s, %.0f Hz)\n  server public key %s\n  watchdog %.0f ms, state %s, "
                "position (%.2f, %.2f, %.2f) um\n",
                r.name.c_str(), node.command_endpoint().c_str(), o.authorised_client_keys.size(),
                o.authorised_client_keys.size() == 1 ? "" : "s", sec.source.c_str(), node.telemetry_endpoint().c_str(),
                o.authenticate_telemetry ? "CURVE" : "open", o.publish_hz, o.server_keys.public_z85.c_str(),
                o.watchdog_ms, o.state_dir.c_str(), p.x_um, p.y_um, p.z_um);
    std::fflush(stdout);
  }
  node.run(g_stop);
  std::fprintf(stderr, "stage node: stopped by a signal\n");
}
}  // namespace

void add_node_command(CLI::App& app) {
  auto a = std::make_shared<NodeArgs>();
  CLI::App* c = app.add_subcommand("node", "Run one node of the distributed system (docs/net.md)");
  c->require_subcommand(1);
  CLI::App* s = c->add_subcommand("stage", "The stage node: moves, limits, position telemetry, watchdog");
  s->add_option("--rig", a->rig, "paper, realistic or a rig JSON file (default paper)");
  s->add_option("--state", a->state_dir, "Folder for the node's keys, recent replies and stage position (default .multiscope/stage)");
  s->add_option("--publish-hz", a->publish_hz, "Position telemetry rate (default 50)")->check(CLI::Range(1.0, 1000.0));
  s->add_flag("--json", a->json, "Print the endpoints as one JSON object");
  s->callback([a] { run_stage_node(*a); });
}

}  // namespace multiscope::cli
