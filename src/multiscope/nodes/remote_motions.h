#pragma once
// The client side of a stage node's moves, shared by RemoteStage and
// RemoteManipulator: a move command is sent once (with a fresh command id),
// and a background thread asks the node for the status of every running move
// every `poll_ms` until it ends. Those questions are also what keeps the
// node's watchdog quiet, so a client whose process hangs or dies lets the
// device stop. One move runs per part ("stage", "arm", "jaws", "wrist"): a new
// one supersedes the last, as on the node.
#include <atomic>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "multiscope/net/request_client.h"
#include "multiscope/nodes/move_states.h"

namespace multiscope::nodes {

class RemoteMotions {
 public:
  // Called once per move with its end: the node's completion, or one made
  // here (MOVE_REFUSED when the node refused or did not answer, STOPPED when
  // it stopped answering, lost the move, or the move was superseded).
  using Finish = std::function<void(const net::pb::MoveCompletion& c)>;

  RemoteMotions(net::RequestClientOptions options, double poll_ms);
  ~RemoteMotions();  // running moves end STOPPED ("closed")
  RemoteMotions(const RemoteMotions&) = delete;
  RemoteMotions& operator=(const RemoteMotions&) = delete;

  void start(net::pb::Envelope e, const std::string& part, Finish finish);
  // Any other request; RuntimeFailure when the node does not answer.
  net::pb::Reply call(net::pb::Envelope e) const;
  const net::RequestClientOptions& options() const { return client_->options(); }

 private:
  struct Pending {
    std::string command_id;
    Finish finish;
  };
  void poll_loop();
  void poll_once();

  double poll_ms_;
  zmq::context_t context_{1};
  mutable std::mutex mu_;  // the client and the pending moves
  std::unique_ptr<net::RequestClient> client_;
  std::map<std::string, Pending> pending_;  // by part
  std::atomic<bool> quit_{false};
  std::thread poller_;
};

// The MoveCompletion a client makes itself (the node did not say).
net::pb::MoveCompletion local_completion(net::pb::MoveState state, const std::string& reason);

}  // namespace multiscope::nodes
