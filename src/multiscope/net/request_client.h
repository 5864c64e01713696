#pragma once
// The client side of a node's request/reply socket: a DEALER that sends one
// Envelope and waits for the Reply with the same command id. On a timeout it
// closes the socket, opens a new one (a "lazy pirate": nothing stale is left
// queued on a dead connection) and sends the same Envelope again, with the
// same command id, so the node executes it at most once.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <zmq.hpp>

#include "multiscope/net/curve_keys.h"
#include "multiscope/net/protocol.h"

namespace multiscope::net {

struct RequestClientOptions {
  std::string endpoint;
  std::string client_name = "client";
  bool curve = false;
  KeyPair client_keys;
  std::string server_public_z85;
  std::chrono::milliseconds timeout{1000};  // per attempt
  int attempts = 3;
};

class RequestClient {
 public:
  RequestClient(zmq::context_t& context, RequestClientOptions options);
  // Fills version, client name and (when empty) a new command id, then sends
  // and retries. nullopt when no attempt got a reply.
  std::optional<pb::Reply> request(pb::Envelope envelope);
  // One attempt with the envelope exactly as given (tests, benchmarks).
  std::optional<pb::Reply> request_once(const pb::Envelope& envelope, std::chrono::milliseconds timeout);
  const RequestClientOptions& options() const { return options_; }

 private:
  void connect();

  zmq::context_t& context_;
  RequestClientOptions options_;
  std::unique_ptr<zmq::socket_t> socket_;
};

// The Reply, or an InputError saying which node did not answer.
pb::Reply require_reply(const std::optional<pb::Reply>& reply, const RequestClientOptions& options);

}  // namespace multiscope::net
