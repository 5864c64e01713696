#pragma once
// The stage node: owns a stage driver (the rig's stage.driver: the simulated
// stage, advanced by the wall clock, or a PI GCS / Zaber controller), answers stage commands on a CURVE-authenticated
// request socket, publishes its position at a fixed rate and every move's end, and runs the watchdog: during a move,
// when the client that started it sends nothing (no command, no heartbeat) for `watchdog_ms`, it stops the stage and
// says why in the move's status and on telemetry.
//
// Its state folder keeps the recent replies (a retried command id is answered,
// not executed twice, also after a restart) and the stage position (a real
// stage keeps its position through a restart of the software; the simulated
// one is given it back). Home is the driver's: the simulated stage goes to
// (0, 0, z_min); a controller references its axes.
#include <atomic>
#include <chrono>
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <zmq.hpp>

#include "multiscope/net/request_server.h"
#include "multiscope/net/telemetry.h"
#include "multiscope/net/zap_handler.h"
#include "multiscope/nodes/node_security.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/stage/simulated_stage.h"
#include "multiscope/stage/stage.h"

namespace multiscope::nodes {

struct StageNodeOptions {
  std::string command_endpoint = "tcp://127.0.0.1:*";
  std::string telemetry_endpoint = "tcp://127.0.0.1:*";
  bool curve = true;  // commands on CURVE with a ZAP handler; off only in in-process tests
  ServerSecurity security;
  stage::StageTravel travel;
  std::string stage_driver = "sim";  // a stage URI (stage/stage_uri.h)
  double watchdog_ms = 200;
  double publish_hz = 50;
  double default_move_timeout_s = 30;
  std::string state_dir;  // "" = nothing kept across restarts
  net::LogFn log;
};

class StageNode {
 public:
  explicit StageNode(StageNodeOptions options);  // binds both sockets
  ~StageNode();
  const std::string& command_endpoint() const { return server_->endpoint(); }
  const std::string& telemetry_endpoint() const { return publisher_->endpoint(); }
  // Serves until `stop` is true (checked at least every few milliseconds).
  void run(const std::atomic<bool>& stop);
  // One turn of the loop: serve requests for up to `max_wait`, advance the
  // stage by the wall clock, finish moves, watchdog, telemetry.
  void turn(std::chrono::milliseconds max_wait);
  // One request's bytes as the command socket receives them: parsed,
  // deduplicated and handled as turn() does, without the socket (the fuzz
  // target feeds it arbitrary bytes). The reply.
  net::pb::Reply answer(const std::string& request_bytes);
  stage::StagePosition position() const { return stage_->position(); }
  const net::RequestServerCounters& counters() const { return server_->counters(); }
  long watchdog_stops() const { return watchdog_stops_; }

 private:
  using Clock = std::chrono::steady_clock;
  struct ActiveMove {
    std::string command_id, client;
    std::future<stage::MoveResult> result;
  };

  net::pb::Reply handle(const net::pb::Envelope& e);
  void observe(const net::pb::Envelope& e);  // the watchdog hears its client
  net::pb::Reply start_move(const net::pb::Envelope& e, std::future<stage::MoveResult> f);
  void collect_finished_move();
  void check_watchdog(Clock::time_point now);
  void publish_position();
  void save_position();
  net::pb::StagePosition position_message() const;
  void remember_completion(const net::pb::MoveCompletion& c);
  void log(const std::string& line) const;

  StageNodeOptions options_;
  zmq::context_t context_;
  std::unique_ptr<net::ZapHandler> zap_;
  std::unique_ptr<net::RequestServer> server_;
  std::unique_ptr<net::Publisher> publisher_;
  std::unique_ptr<stage::Stage> stage_;
  stage::SimulatedStage* sim_ = nullptr;  // stage_ when it is the simulated one (the node advances its clock)
  Clock::time_point started_{};
  std::optional<ActiveMove> move_;
  std::map<std::string, net::pb::MoveCompletion> completions_;
  std::deque<std::string> completion_order_;
  std::string controller_;  // the client of the running move
  Clock::time_point last_heard_{}, last_advance_{}, next_publish_{};
  long watchdog_stops_ = 0;
  stage::StagePosition saved_position_{1e300, 0, 0};
};

}  // namespace multiscope::nodes
