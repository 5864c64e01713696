#pragma once
// The stage node: owns a stage driver (the rig's stage.driver: the simulated
// stage, advanced by the wall clock, or a PI GCS / Zaber controller), answers stage commands on a CURVE-authenticated
// request socket, publishes its position at a fixed rate and every move's end, and runs the watchdog: during a move,
// when the client that started it sends nothing (no command, no heartbeat) for `watchdog_ms`, it stops the stage and
// says why in the move's status and on telemetry.
//
// With a manipulator (the rig's manipulator.driver), it serves the gripper's
// arm, jaws and wrist on the same socket, with the same refusals, futures and
// watchdog (stage_node_arm.cpp): the arm, the jaws and the wrist each run one
// move at a time, beside the stage's. A silent client stops the device it
// commanded; Stop stops one device or both.
//
// Its state folder keeps the recent replies (a retried command id is answered,
// not executed twice, also after a restart) and the stage position (a real
// stage keeps its position through a restart of the software; the simulated
// one is given it back). Home is the driver's: the simulated stage goes to
// (0, 0, z_min); a controller references its axes.
#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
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
#include "multiscope/nodes/active_motions.h"
#include "multiscope/nodes/node_security.h"
#include "multiscope/nodes/stage_world.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/stage/manipulator.h"
#include "multiscope/stage/simulated_manipulator.h"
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
  // The gripper's manipulator: "" (none) or "sim" (the simulated one, on the wall clock), within `manipulator_travel`.
  std::string manipulator_driver;
  stage::StageTravel manipulator_travel = stage::SimulatedManipulator::default_travel();
  // Where the simulated arm starts (nothing: the top of its travel over (0, 0)).
  std::optional<stage::StagePosition> manipulator_start;
  // The simulator's world between the simulated stage and the simulated manipulator (both required).
  std::shared_ptr<StageWorld> world;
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
  const stage::Manipulator* manipulator() const { return arm_.get(); }
  const net::RequestServerCounters& counters() const { return server_->counters(); }
  long watchdog_stops() const { return watchdog_stops_; }

 private:
  using Clock = std::chrono::steady_clock;
  using Poll = std::function<std::optional<net::pb::MoveCompletion>()>;

  net::pb::Reply handle(const net::pb::Envelope& e);
  net::pb::Reply handle_arm(const net::pb::Envelope& e);  // stage_node_arm.cpp
  void observe(const net::pb::Envelope& e);               // the watchdog hears its client
  // A move of `part` ("stage", "arm", "jaws", "wrist"): refused at once when `poll` has its end already.
  net::pb::Reply start_move(const net::pb::Envelope& e, const std::string& part, Poll poll);
  Poll stage_poll(std::future<stage::MoveResult> f) const;
  void collect_finished_moves();
  void check_watchdog(Clock::time_point now);
  void stop_device(const std::string& device, const std::string& why);  // "stage", "arm" or "" (both)
  void advance_simulation(double dt_s);  // the simulated devices and the world, in small steps
  void publish_position();
  void save_position();
  net::pb::StagePosition position_message() const;
  net::pb::ArmState arm_message() const;  // the manipulator now (a node with one)
  void fill_position(net::pb::Reply& reply) const;
  void remember_completion(const net::pb::MoveCompletion& c);
  void log(const std::string& line) const;

  StageNodeOptions options_;
  zmq::context_t context_;
  std::unique_ptr<net::ZapHandler> zap_;
  std::unique_ptr<net::RequestServer> server_;
  std::unique_ptr<net::Publisher> publisher_;
  std::unique_ptr<stage::Stage> stage_;
  stage::SimulatedStage* sim_ = nullptr;  // stage_ when it is the simulated one (the node advances its clock)
  std::unique_ptr<stage::Manipulator> arm_;
  stage::SimulatedManipulator* arm_sim_ = nullptr;
  Clock::time_point started_{};
  ActiveMotions motions_;
  std::map<std::string, net::pb::MoveCompletion> completions_;
  std::deque<std::string> completion_order_;
  Clock::time_point last_advance_{}, next_publish_{};
  long watchdog_stops_ = 0;
  std::vector<std::string> world_events_;  // since the last "stage.world"
  stage::StagePosition saved_position_{1e300, 0, 0};
};

}  // namespace multiscope::nodes
