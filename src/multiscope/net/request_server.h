#pragma once
// The request/reply side of a node: a ROUTER socket, so any number of clients
// (DEALER or REQ) can talk to it at once, and every request is answered:
// bytes that are not a valid Envelope get an error reply and a log line, a
// repeated command id gets its stored reply (ReplyStore), and the rest go to
// the node's handler. The server never throws on bad input; it serves on.
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <zmq.hpp>

#include "multiscope/net/curve_keys.h"
#include "multiscope/net/protocol.h"
#include "multiscope/net/reply_store.h"
#include "multiscope/net/zap_handler.h"

namespace multiscope::net {

struct RequestServerOptions {
  std::string endpoint = "tcp://127.0.0.1:*";  // "*" port: any free one (see endpoint())
  // CURVE: the node's key pair; clients are checked by the context's ZapHandler.
  bool curve = false;
  KeyPair server_keys;
  std::string reply_journal;  // "" = remember replies in memory only
  std::size_t reply_capacity = 1024;
  // Which commands are remembered for dedup (default: all). Read-only ones
  // (position, heartbeat) may be left out: executing them twice is harmless.
  std::function<bool(const pb::Envelope&)> remembered;
  LogFn log;
};

struct RequestServerCounters {
  long requests = 0;    // valid envelopes handled
  long rejected = 0;    // error replies for bad bytes
  long duplicates = 0;  // answered from the store
};

class RequestServer {
 public:
  using Handler = std::function<pb::Reply(const pb::Envelope&)>;
  // Seen for every valid envelope, duplicates included, before dedup (the
  // stage watchdog hears its client through it).
  using Observer = std::function<void(const pb::Envelope&)>;

  RequestServer(zmq::context_t& context, RequestServerOptions options);
  // The bound endpoint, with the actual port.
  const std::string& endpoint() const { return endpoint_; }
  // Waits up to `timeout` for a request, then answers every waiting one.
  // Returns how many it answered.
  int serve_for(std::chrono::milliseconds timeout, const Handler& handle, const Observer& observe = {});
  // One request's bytes as the socket received them from `peer`: parsed,
  // deduplicated and handled (what serve_for does with each request, without
  // the socket, so that the nodes' request handling can be fuzzed). The
  // reply to send; never throws on bad bytes.
  pb::Reply respond(const void* data, std::size_t size, const std::string& peer, const Handler& handle,
                    const Observer& observe = {});
  const RequestServerCounters& counters() const { return counters_; }
  const ReplyStore& replies() const { return store_; }

 private:
  void answer(std::vector<zmq::message_t>& frames, const Handler& handle, const Observer& observe);
  void log(const std::string& line) const;

  RequestServerOptions options_;
  net::pb::Reply handle_guarded(const net::pb::Envelope& e, const Handler& handle) const;

  zmq::socket_t socket_;
  std::string endpoint_;
  ReplyStore store_;
  RequestServerCounters counters_;
};

// Applies the socket options every multiscope socket gets (size limit, no
// linger) and, with `curve`, makes it a CURVE server with `keys`.
void configure_server_socket(zmq::socket_t& socket, bool curve, const KeyPair& keys);
// Binds `socket` to `endpoint`: a malformed endpoint is an InputError, an
// address the system will not give (in use, not ours) a RuntimeFailure; both
// name the endpoint and `what` binds it.
void bind_socket(zmq::socket_t& socket, const std::string& endpoint, const std::string& what);
// Connects `socket` to `endpoint`; a malformed endpoint is an InputError.
void connect_socket(zmq::socket_t& socket, const std::string& endpoint, const std::string& what);
// Makes `socket` a CURVE client of the server with public key `server_public_z85`.
void configure_curve_client(zmq::socket_t& socket, const KeyPair& client_keys, const std::string& server_public_z85);

}  // namespace multiscope::net
