// multiscope web: the web node, the operator page over HTTP (docs/web.md).
// The node is multiscope::web::WebNode; this shell reads the rig, the keys,
// the token and the signals, prints the address and runs it until SIGINT or
// SIGTERM.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "multiscope/common/error.h"
#include "multiscope/nodes/node_security.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/web/web_node.h"
#include "stop_signals.h"

namespace multiscope::cli {

namespace {
struct WebArgs {
  std::string rig = "paper", bind = "127.0.0.1:8080", token, token_file, assets;
  std::string stage, stage_telemetry, vision, vision_telemetry, operator_node, keys_state = ".multiscope/stage", parts;
  double stream_fps = 30;
  bool no_stage = false, no_vision = false, json = false;
};

// A node's bind address as a client's address: "*" and 0.0.0.0 mean this machine.
std::string client_endpoint(std::string endpoint, const std::string& what) {
  if (endpoint.find(":*") != std::string::npos)
    throw InputError(what + " " + endpoint + ": the rig leaves the port to the node; give the node's printed endpoint");
  const auto any = endpoint.find("0.0.0.0");
  if (any != std::string::npos) endpoint.replace(any, 7, "127.0.0.1");
  return endpoint;
}

// Beside the executable: <bin>/../web/dist, where the build puts the bundle.
std::string default_assets() {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) return "web/dist";
  self[n] = 0;
  return (std::filesystem::path(self).parent_path().parent_path() / "web" / "dist").string();
}

std::string read_token_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("--token-file " + path + ": cannot read it");
  std::string token;
  std::getline(in, token);
  while (!token.empty() && (token.back() == '\r' || token.back() == ' ')) token.pop_back();
  if (token.empty()) throw InputError("--token-file " + path + ": empty");
  return token;
}

// The web node's CURVE client of one node, named "web".
net::RequestClientOptions web_client(const nodes::ClientSecurity& sec, const std::string& endpoint,
                                     std::chrono::milliseconds timeout, int attempts) {
  net::RequestClientOptions c;
  c.endpoint = endpoint;
  c.client_name = "web";
  c.curve = true;
  c.client_keys = sec.client_keys;
  c.server_public_z85 = sec.server_public_z85;
  c.timeout = timeout;
  c.attempts = attempts;
  return c;
}

void run_web_node(const WebArgs& a) {
  const rig::RigConfig r = rig::load_rig(a.rig);
  web::WebNodeOptions o;
  o.bind = web::parse_bind_address(a.bind);
  if (!a.token.empty() && !a.token_file.empty()) throw InputError("--token and --token-file: give one");
  o.token = a.token_file.empty() ? a.token : read_token_file(a.token_file);
  o.assets_dir = a.assets.empty() ? default_assets() : a.assets;
  o.rig = r;
  o.parts_db = a.parts.empty() ? r.parts_db : a.parts;
  // The keys only when the node is a client of some node (a rig without keys reads them from --keys-state).
  const bool client = !a.no_stage || !a.no_vision || !a.operator_node.empty();
  const nodes::ClientSecurity sec =
      client ? nodes::client_security(r.network.security, a.keys_state) : nodes::ClientSecurity{};
  if (!a.no_stage) {
    web::StageLinkOptions s;
    s.commands = web_client(sec, client_endpoint(a.stage.empty() ? r.network.stage : a.stage, "--stage"),
                            std::chrono::milliseconds(500), 2);
    s.telemetry.endpoint =
        client_endpoint(a.stage_telemetry.empty() ? r.network.stage_telemetry : a.stage_telemetry, "--stage-telemetry");
    s.telemetry.topics = {"stage."};
    if (r.network.security.authenticate_telemetry) {
      s.telemetry.curve = true;
      s.telemetry.client_keys = sec.client_keys;
      s.telemetry.server_public_z85 = sec.server_public_z85;
    }
    s.travel = r.stage;
    o.stage = s;
  }
  if (!a.no_vision) {
    web::VisionLinkOptions v;
    v.commands = web_client(sec, client_endpoint(a.vision.empty() ? r.network.vision : a.vision, "--vision"),
                            std::chrono::milliseconds(1000), 2);
    v.telemetry.endpoint = client_endpoint(a.vision_telemetry.empty() ? r.network.vision_telemetry : a.vision_telemetry,
                                           "--vision-telemetry");
    v.telemetry.topics = {"vision.frame", "vision.images", "vision.task"};
    if (r.network.security.authenticate_telemetry) {
      v.telemetry.curve = true;
      v.telemetry.client_keys = sec.client_keys;
      v.telemetry.server_public_z85 = sec.server_public_z85;
    }
    v.rig = r;
    v.stream_fps = a.stream_fps;
    o.vision = v;
  }
  if (!a.operator_node.empty()) {
    web::OperatorLinkOptions op;
    // A sample late by more than the operator's input timeout is worth nothing: no retry.
    op.commands = web_client(sec, client_endpoint(a.operator_node, "--operator"), std::chrono::milliseconds(300), 1);
    o.operator_node = op;
  }
  o.log = [](const std::string& line) { std::fprintf(stderr, "web node: %s\n", line.c_str()); };
  const std::atomic<bool>& stop = install_stop_signals();
  std::signal(SIGPIPE, SIG_IGN);  // a browser closing a connection must not end the node

  web::WebNode node(o);
  if (a.json) {
    std::cout << nlohmann::json{{"node", "web"},
                                {"url", node.url()},
                                {"port", node.port()},
                                {"token_required", !o.token.empty()},
                                {"assets", o.assets_dir},
                                {"stage", o.stage ? o.stage->commands.endpoint : ""},
                                {"vision", o.vision ? o.vision->commands.endpoint : ""},
                                {"operator", o.operator_node ? o.operator_node->commands.endpoint : ""},
                                {"parts_db", o.parts_db}}
                     .dump()
              << std::endl;
  } else {
    std::printf("web node (rig %s)\n  page      %s%s\n  stage     %s\n  vision    %s\n  parts     %s\n", r.name.c_str(),
                node.url().c_str(), o.token.empty() ? "" : "?token=...",
                o.stage ? o.stage->commands.endpoint.c_str() : "(none)",
                o.vision ? o.vision->commands.endpoint.c_str() : "(none)", o.parts_db.c_str());
    std::fflush(stdout);
  }
  node.run(stop);
  std::fprintf(stderr, "web node: stopped by a signal\n");
}
}  // namespace

void add_web_command(CLI::App& app) {
  auto a = std::make_shared<WebArgs>();
  CLI::App* c = app.add_subcommand("web", "The web node: the operator page over HTTP (docs/web.md)");
  c->add_option("--rig", a->rig, "paper, realistic or a rig JSON file (default paper)");
  c->add_option("--bind", a->bind, "HOST:PORT to serve on (default 127.0.0.1:8080; port 0: any free one)");
  c->add_option("--token", a->token, "Token a browser must present (required off loopback; >= 16 characters)");
  c->add_option("--token-file", a->token_file, "Read the token from the first line of this file");
  c->add_option("--assets", a->assets, "Folder of the built page (default: beside the executable, ../web/dist)");
  c->add_option("--stage", a->stage, "The stage node's command endpoint (default: the rig's)");
  c->add_option("--stage-telemetry", a->stage_telemetry, "The stage node's telemetry endpoint (default: the rig's)");
  c->add_option("--keys-state", a->keys_state,
                "State folder holding the nodes' keys when the rig lists none (default .multiscope/stage)");
  c->add_flag("--no-stage", a->no_stage, "Run without a stage node");
  c->add_option("--vision", a->vision, "The vision node's command endpoint (default: the rig's)");
  c->add_option("--vision-telemetry", a->vision_telemetry, "The vision node's telemetry endpoint (default: the rig's)");
  c->add_flag("--no-vision", a->no_vision, "Run without a vision node (no views)");
  c->add_option("--operator", a->operator_node,
                "The operator node's command endpoint, for the page's gamepad (run it with --master page; default: "
                "no gamepad)");
  c->add_option("--stream-fps", a->stream_fps, "Frame rate asked of the vision node while a page watches (default 30)")
      ->check(CLI::Range(1.0, 120.0));
  c->add_option("--parts", a->parts, "Parts database (default: the rig's parts_db)");
  c->add_flag("--json", a->json, "Print the address as one JSON object");
  c->callback([a] { run_web_node(*a); });
}

}  // namespace multiscope::cli
