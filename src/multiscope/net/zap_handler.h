#pragma once
// The ZeroMQ authentication (ZAP, RFC 27) handler of a node: a thread that
// answers libzmq's questions on inproc://zeromq.zap.01 for every CURVE
// handshake on the node's context, accepting only listed client public keys.
// A refused client never completes its handshake, so none of its messages
// reaches the node.
#include <atomic>
#include <functional>
#include <set>
#include <string>
#include <thread>
#include <zmq.hpp>

namespace multiscope::net {

using LogFn = std::function<void(const std::string&)>;

class ZapHandler {
 public:
  // Binds before returning, so sockets made afterwards are covered.
  ZapHandler(zmq::context_t& context, std::set<std::string> authorised_public_z85, LogFn log = {});
  ~ZapHandler();
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;

  long accepted() const { return accepted_; }
  long refused() const { return refused_; }

 private:
  void serve();

  zmq::socket_t socket_;
  std::set<std::string> authorised_;
  LogFn log_;
  std::atomic<bool> stop_{false};
  std::atomic<long> accepted_{0}, refused_{0};
  std::thread thread_;
};

}  // namespace multiscope::net
