#include "multiscope/net/request_client.h"

#include "multiscope/common/error.h"
#include "multiscope/net/request_server.h"

namespace multiscope::net {

RequestClient::RequestClient(zmq::context_t& context, RequestClientOptions options)
    : context_(context), options_(std::move(options)) {
  if (options_.attempts < 1) throw InputError("request client: attempts must be at least 1");
  connect();
}

void RequestClient::connect() {
  socket_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::dealer);
  socket_->set(zmq::sockopt::linger, 0);
  socket_->set(zmq::sockopt::maxmsgsize, int64_t(kZmqMaxMessageBytes));
  if (options_.curve) configure_curve_client(*socket_, options_.client_keys, options_.server_public_z85);
  connect_socket(*socket_, options_.endpoint, "request client " + options_.client_name);
}

std::optional<pb::Reply> RequestClient::request_once(const pb::Envelope& e, std::chrono::milliseconds timeout) {
  const std::string bytes = serialize(e);
  // The empty delimiter frame makes the DEALER look like a REQ to the server.
  socket_->send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
  socket_->send(zmq::buffer(bytes), zmq::send_flags::none);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    zmq::pollitem_t item{socket_->handle(), 0, ZMQ_POLLIN, 0};
    try {
      if (zmq::poll(&item, 1, left) == 0) continue;
    } catch (const zmq::error_t& err) {
      if (err.num() == EINTR) continue;
      throw;
    }
    std::vector<zmq::message_t> frames;
    bool more = true;
    while (more) {
      zmq::message_t m;
      (void)socket_->recv(m, zmq::recv_flags::none);
      more = m.more();
      frames.push_back(std::move(m));
    }
    pb::Reply r;
    if (!r.ParseFromArray(frames.back().data(), int(frames.back().size()))) continue;
    // A late reply to an earlier command is not this one's.
    if (r.command_id() != e.command_id() && !r.command_id().empty()) continue;
    return r;
  }
}

std::optional<pb::Reply> RequestClient::request(pb::Envelope e) {
  e.set_version(kProtocolVersion);
  if (e.client().empty()) e.set_client(options_.client_name);
  if (e.command_id().empty()) e.set_command_id(new_command_id());
  for (int attempt = 0; attempt < options_.attempts; ++attempt) {
    if (attempt > 0) connect();  // a fresh socket: the old connection may be dead
    if (auto r = request_once(e, options_.timeout)) return r;
  }
  return std::nullopt;
}

pb::Reply require_reply(const std::optional<pb::Reply>& reply, const RequestClientOptions& o) {
  if (!reply)
    throw RuntimeFailure(o.endpoint + ": no reply after " + std::to_string(o.attempts) + " attempts of " +
                         std::to_string(o.timeout.count()) + " ms");
  return *reply;
}

}  // namespace multiscope::net
