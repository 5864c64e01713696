#pragma once
// Telemetry: a node publishes Telemetry messages on a PUB socket, two frames
// each (topic, message); subscribers pick topics by prefix. Publishing never
// blocks the node: a slow subscriber loses messages (sequence gaps show it)
// instead of stalling the stage loop.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "multiscope/net/curve_keys.h"
#include "multiscope/net/protocol.h"

namespace multiscope::net {

struct PublisherOptions {
  std::string endpoint = "tcp://127.0.0.1:*";
  std::string source;  // the node's name, in every message
  bool curve = false;  // authenticated telemetry (subscribers checked by the ZapHandler)
  KeyPair server_keys;
  int send_high_water_mark = 1000;  // messages queued per subscriber before dropping
};

class Publisher {
 public:
  Publisher(zmq::context_t& context, PublisherOptions options);
  const std::string& endpoint() const { return endpoint_; }
  // Fills version, source, sequence and sent time, then sends.
  void publish(const std::string& topic, pb::Telemetry message);
  std::uint64_t sequence() const { return sequence_; }

 private:
  PublisherOptions options_;
  zmq::socket_t socket_;
  std::string endpoint_;
  std::uint64_t sequence_ = 0;
};

struct SubscriberOptions {
  std::string endpoint;
  std::vector<std::string> topics{""};  // prefixes; "" = everything
  bool curve = false;
  KeyPair client_keys;
  std::string server_public_z85;
};

struct TelemetryMessage {
  std::string topic;
  pb::Telemetry message;
  std::int64_t received_unix_ns = 0;
};

class Subscriber {
 public:
  Subscriber(zmq::context_t& context, SubscriberOptions options);
  // The next valid message within `timeout`; messages that do not parse are skipped.
  std::optional<TelemetryMessage> receive(std::chrono::milliseconds timeout);
  long dropped_invalid() const { return dropped_invalid_; }

 private:
  zmq::socket_t socket_;
  long dropped_invalid_ = 0;
};

std::int64_t unix_time_ns();

}  // namespace multiscope::net
