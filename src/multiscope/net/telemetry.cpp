#include "multiscope/net/telemetry.h"

#include "multiscope/net/request_server.h"

namespace multiscope::net {

std::int64_t unix_time_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Publisher::Publisher(zmq::context_t& context, PublisherOptions options)
    : options_(std::move(options)), socket_(context, zmq::socket_type::pub) {
  configure_server_socket(socket_, options_.curve, options_.server_keys);
  socket_.set(zmq::sockopt::sndhwm, options_.send_high_water_mark);
  bind_socket(socket_, options_.endpoint, "telemetry publisher " + options_.source);
  endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
}

void Publisher::publish(const std::string& topic, pb::Telemetry m) {
  m.set_version(kProtocolVersion);
  m.set_source(options_.source);
  m.set_sequence(++sequence_);
  m.set_sent_unix_ns(unix_time_ns());
  const std::string bytes = serialize(m);
  // PUB never blocks: with no subscriber or a full queue the message is dropped.
  socket_.send(zmq::buffer(topic), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
  socket_.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
}

Subscriber::Subscriber(zmq::context_t& context, SubscriberOptions o) : socket_(context, zmq::socket_type::sub) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.set(zmq::sockopt::maxmsgsize, int64_t(kZmqMaxMessageBytes));
  if (o.curve) configure_curve_client(socket_, o.client_keys, o.server_public_z85);
  for (const auto& t : o.topics) socket_.set(zmq::sockopt::subscribe, t);
  connect_socket(socket_, o.endpoint, "telemetry subscriber");
}

std::optional<TelemetryMessage> Subscriber::receive(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    try {
      if (zmq::poll(&item, 1, std::max<std::chrono::milliseconds>(left, std::chrono::milliseconds(0))) == 0) {
        if (left.count() <= 0) return std::nullopt;
        continue;
      }
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      throw;
    }
    std::vector<zmq::message_t> frames;
    bool more = true;
    while (more) {
      zmq::message_t m;
      (void)socket_.recv(m, zmq::recv_flags::none);
      more = m.more();
      frames.push_back(std::move(m));
    }
    TelemetryMessage t;
    t.received_unix_ns = unix_time_ns();
    if (frames.size() != 2 || !t.message.ParseFromArray(frames[1].data(), int(frames[1].size())) ||
        t.message.version() != kProtocolVersion) {
      ++dropped_invalid_;
      continue;
    }
    t.topic = frames[0].to_string();
    return t;
  }
}

}  // namespace multiscope::net
