#pragma once
// The operator node: teleoperation of the stage, or of the gripper's arm,
// from a master device, with motion scaling (um per stylus mm), a dead-man
// rule (no input, or the enabling button released: the motion stops at once)
// and take-over: the operator takes the devices from the automatic task of
// the vision node (which stops them) and hands them back (optionally
// resuming it). The stylus feels a wall near the travel limits. The master
// is the node's own (a script, the keyboard) or the operator page's gamepad,
// whose samples arrive as MasterInput requests (RelayedMaster).
//
// Motion is rate control: each turn (50 Hz) while the operator moves, a
// short move (`lookahead_s` of the commanded velocity, within the travel)
// supersedes the last one, so the stage runs smoothly and stops within the
// lookahead if the commands stop; these commands are also what keeps the
// stage watchdog quiet, so a dead operator process lets the stage stop.
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <zmq.hpp>

#include "multiscope/net/request_client.h"
#include "multiscope/net/request_server.h"
#include "multiscope/net/zap_handler.h"
#include "multiscope/nodes/master_device.h"
#include "multiscope/nodes/node_security.h"
#include "multiscope/nodes/relayed_master.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::nodes {

struct OperatorNodeOptions {
  std::string command_endpoint = "tcp://127.0.0.1:*";  // status requests
  bool curve = true;
  ServerSecurity security;          // authenticate_telemetry unused: the operator node publishes nothing
  net::RequestClientOptions stage;  // the stage node (client "operator")
  std::optional<net::RequestClientOptions> vision;  // take-over / hand-back; none: no automatic task to take from
  stage::StageTravel travel;
  std::optional<stage::StageTravel> arm_travel;  // the manipulator's; none: the motion drives the stage only
  double scale_um_per_mm = 100;                  // motion scaling: stage um per stylus mm (and um/s per mm/s)
  double input_timeout_ms = 100;                 // dead-man: no input for this long stops the stage
  double rate_hz = 50;
  double lookahead_s = 0.1;
  double wall_um = 200;  // the stylus feels the travel limit from this far
  double wall_n_per_um = 0.01;
  net::LogFn log;
  // Events for the operator's screen: ("take_over", ""), ("moving", ""), ("stop", reason), ...
  std::function<void(const std::string& event, const std::string& detail)> on_event;
};

class OperatorNode {
 public:
  OperatorNode(OperatorNodeOptions options, std::unique_ptr<MasterDevice> master);
  ~OperatorNode();
  const std::string& command_endpoint() const { return server_->endpoint(); }
  // Runs until `stop`, or the master asks to quit.
  void run(const std::atomic<bool>& stop);
  net::pb::OperatorStatus status() const;
  // One request's bytes as the command socket receives them, answered as
  // run() does, without the socket (the fuzz target feeds it arbitrary bytes).
  net::pb::Reply answer(const std::string& request_bytes);

 private:
  using Clock = std::chrono::steady_clock;
  void turn();
  net::pb::Reply handle(const net::pb::Envelope& e);
  void take_over();
  void hand_back(bool resume);
  void command_motion(const cv::Point3d& v_um_s);
  void stop_motion(const std::string& why);
  cv::Point3d wall_force(const cv::Point3d& v_um_s) const;
  void note_position(const net::pb::StagePosition& p);
  void note_arm(const net::pb::ArmState& a);
  void read_positions();
  void switch_target(MasterTarget target);
  const stage::StageTravel& target_travel() const;
  cv::Point3d& target_position();
  const cv::Point3d& target_position() const;
  void event(const std::string& name, const std::string& detail = "");
  void log(const std::string& line) const;

  OperatorNodeOptions options_;
  std::unique_ptr<MasterDevice> master_;
  RelayedMaster* relayed_ = nullptr;  // master_, when it is the relayed one
  zmq::context_t context_;
  std::unique_ptr<net::ZapHandler> zap_;
  std::unique_ptr<net::RequestServer> server_;
  std::unique_ptr<net::RequestClient> stage_, vision_;
  bool in_control_ = false, moving_ = false, quit_ = false;
  bool input_fresh_ = false, dead_man_ = false;
  Clock::time_point last_input_{};
  bool had_input_ = false;
  cv::Point3d stylus_velocity_mm_s_, velocity_um_s_, force_n_, position_um_, arm_position_um_;
  MasterTarget target_ = MasterTarget::stage;  // what the motion drives (moving_ is about it)
  double sample_scale_um_per_mm_ = 0;          // the last sample's own scaling (0: the node's)
  std::string last_stop_reason_;
};

}  // namespace multiscope::nodes
