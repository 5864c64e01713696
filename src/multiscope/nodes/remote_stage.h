#pragma once
// A stage::Stage that is the stage node across the network, so that code
// written for a stage (the selective field of view, experiments) drives the
// stage node unchanged. Moves return a future that a background thread
// fulfils by asking the node for the move's status every `poll_ms`; those
// questions are also what keeps the node's watchdog quiet while a move runs,
// so a RemoteStage whose process hangs or dies lets the stage stop.
#include <atomic>
#include <future>
#include <mutex>
#include <optional>
#include <thread>
#include <zmq.hpp>

#include "multiscope/net/request_client.h"
#include "multiscope/stage/stage.h"

namespace multiscope::nodes {

class RemoteStage : public stage::Stage {
 public:
  // `limits` are the rig's (the node enforces its own too).
  RemoteStage(net::RequestClientOptions options, stage::StageTravel limits, double poll_ms = 20);
  ~RemoteStage() override;

  std::future<stage::MoveResult> move_to(const stage::MoveRequest& request) override;
  void stop(const std::string& why) override;
  std::future<stage::MoveResult> home() override;
  void set_velocity(double um_s) override;  // InputError with the node's reason when refused
  double velocity() const override;
  stage::StagePosition position() const override;
  bool moving() const override;
  const stage::StageTravel& limits() const override { return limits_; }

 private:
  struct Pending {
    std::string command_id;
    std::promise<stage::MoveResult> done;
  };
  std::future<stage::MoveResult> start(net::pb::Envelope e);
  net::pb::Reply call(net::pb::Envelope e) const;
  net::pb::StagePosition position_message() const;
  void poll_loop();

  stage::StageTravel limits_;
  double poll_ms_;
  zmq::context_t context_{1};
  mutable std::mutex mu_;  // the client and the pending move
  std::unique_ptr<net::RequestClient> client_;
  std::optional<Pending> pending_;
  std::atomic<bool> quit_{false};
  std::thread poller_;
};

}  // namespace multiscope::nodes
