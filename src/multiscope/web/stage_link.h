#pragma once
// The web node's link to the stage node: commands (jog, move, stop) through
// a nodes::RemoteStage, whose status polls keep the stage watchdog quiet
// while a move the page started runs, and the readout from the node's
// position telemetry, so that showing the position costs the stage node no
// request per page refresh.
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "multiscope/net/request_client.h"
#include "multiscope/net/telemetry.h"
#include "multiscope/nodes/remote_stage.h"

namespace multiscope::web {

struct StageLinkOptions {
  net::RequestClientOptions commands;  // endpoint, CURVE keys, client name
  net::SubscriberOptions telemetry;    // endpoint (and keys when telemetry is authenticated)
  stage::StageTravel travel;
};

struct StageReadout {
  bool known = false;  // a position arrived (telemetry or a request)
  double x_um = 0, y_um = 0, z_um = 0;
  bool moving = false;
  double age_s = 0;                               // since the position was sent
  std::string last_move_state, last_move_reason;  // the newest move's end ("" before one)
  bool arm_known = false;                         // the node has a manipulator and published it
  double arm_x_um = 0, arm_y_um = 0, arm_z_um = 0, jaw_width_um = 0;
  bool arm_moving = false;
};

class StageLink {
 public:
  explicit StageLink(StageLinkOptions options);
  ~StageLink();
  StageLink(const StageLink&) = delete;
  StageLink& operator=(const StageLink&) = delete;

  StageReadout readout() const;
  // Relative to the current position; InputError with the node's reason when refused.
  void jog(double dx_um, double dy_um);
  void move_to(double x_um, double y_um);
  void stop(const std::string& why);  // the stage and the node's manipulator

 private:
  void listen();
  void note_refusal(std::future<stage::MoveResult>& f);

  StageLinkOptions options_;
  std::unique_ptr<nodes::RemoteStage> stage_;
  zmq::context_t context_{1};
  mutable std::mutex mu_;  // readout_
  StageReadout readout_;
  std::int64_t readout_sent_ns_ = 0;
  std::atomic<bool> quit_{false};
  std::thread listener_;
};

}  // namespace multiscope::web
