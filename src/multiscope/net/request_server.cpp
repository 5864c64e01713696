#include "multiscope/net/request_server.h"

#include <cerrno>
#include <vector>

#include "multiscope/common/error.h"

namespace multiscope::net {

void configure_server_socket(zmq::socket_t& socket, bool curve, const KeyPair& keys) {
  socket.set(zmq::sockopt::linger, 0);
  socket.set(zmq::sockopt::maxmsgsize, int64_t(kZmqMaxMessageBytes));
  if (curve) {
    check_z85_key(keys.secret_z85, "server secret key");
    socket.set(zmq::sockopt::curve_server, true);
    socket.set(zmq::sockopt::curve_secretkey, keys.secret_z85);
    socket.set(zmq::sockopt::zap_domain, "multiscope");
  }
}

void bind_socket(zmq::socket_t& socket, const std::string& endpoint, const std::string& what) {
  try {
    socket.bind(endpoint);
  } catch (const zmq::error_t& e) {
    const std::string why = what + ": cannot bind " + endpoint + " (" + e.what() + ")";
    if (e.num() == EINVAL || e.num() == EPROTONOSUPPORT) throw InputError(why);
    throw RuntimeFailure(why);
  }
}

void connect_socket(zmq::socket_t& socket, const std::string& endpoint, const std::string& what) {
  try {
    socket.connect(endpoint);
  } catch (const zmq::error_t& e) {
    const std::string why = what + ": cannot connect to " + endpoint + " (" + e.what() + ")";
    if (e.num() == EINVAL || e.num() == EPROTONOSUPPORT) throw InputError(why);
    throw RuntimeFailure(why);
  }
}

void configure_curve_client(zmq::socket_t& socket, const KeyPair& client_keys, const std::string& server_public_z85) {
  check_z85_key(server_public_z85, "server public key");
  check_z85_key(client_keys.public_z85, "client public key");
  check_z85_key(client_keys.secret_z85, "client secret key");
  socket.set(zmq::sockopt::curve_serverkey, server_public_z85);
  socket.set(zmq::sockopt::curve_publickey, client_keys.public_z85);
  socket.set(zmq::sockopt::curve_secretkey, client_keys.secret_z85);
}

RequestServer::RequestServer(zmq::context_t& context, RequestServerOptions options)
    : options_(std::move(options)),
      socket_(context, zmq::socket_type::router),
      store_(options_.reply_journal, options_.reply_capacity) {
  configure_server_socket(socket_, options_.curve, options_.server_keys);
  bind_socket(socket_, options_.endpoint, "request server");
  endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
}

void RequestServer::log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

int RequestServer::serve_for(std::chrono::milliseconds timeout, const Handler& handle, const Observer& observe) {
  zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
  try {
    if (zmq::poll(&item, 1, timeout) == 0) return 0;
  } catch (const zmq::error_t& e) {
    if (e.num() == EINTR) return 0;  // a signal: let the caller look at its stop flag
    throw;
  }
  int answered = 0;
  while (true) {
    std::vector<zmq::message_t> frames;
    zmq::message_t first;
    if (!socket_.recv(first, zmq::recv_flags::dontwait)) break;
    bool more = first.more();
    frames.push_back(std::move(first));
    while (more) {
      zmq::message_t m;
      (void)socket_.recv(m, zmq::recv_flags::none);
      more = m.more();
      frames.push_back(std::move(m));
    }
    answer(frames, handle, observe);
    ++answered;
  }
  return answered;
}

// The handler's reply; what it throws becomes the reply of its class
// (docs/errors.md): bad input, a runtime failure, or an internal error.
pb::Reply RequestServer::handle_guarded(const pb::Envelope& e, const Handler& handle) const {
  pb::ErrorCode code = pb::INTERNAL;
  std::string why;
  try {
    return handle(e);
  } catch (const InputError& ex) {
    code = pb::BAD_ARGUMENT, why = ex.what();
  } catch (const RuntimeFailure& ex) {
    code = pb::FAILED, why = ex.what();
  } catch (const std::exception& ex) {
    why = std::string("internal error: ") + ex.what();
  }
  log("command " + e.command_id() + " (" + payload_name(e) + ") failed: " + pb::ErrorCode_Name(code) + ": " + why);
  return error_reply(e.command_id(), code, why);
}

pb::Reply RequestServer::respond(const void* data, std::size_t size, const std::string& peer, const Handler& handle,
                                 const Observer& observe) {
  pb::Reply reply;
  ParsedRequest parsed = parse_request(data, size);
  if (!parsed.envelope) {
    ++counters_.rejected;
    reply = parsed.error;
    log("rejected a request from " + peer + ": " + pb::ErrorCode_Name(reply.code()) + ": " + reply.reason());
  } else {
    const pb::Envelope& e = *parsed.envelope;
    if (observe) observe(e);
    if (const pb::Reply* stored = store_.find(e.command_id())) {
      ++counters_.duplicates;
      reply = *stored;
      reply.set_duplicate(true);
      log("repeated command " + e.command_id() + " (" + payload_name(e) + ") from '" + e.client() +
          "': answered with the stored reply");
    } else {
      ++counters_.requests;
      reply = handle_guarded(e, handle);
      reply.set_version(kProtocolVersion);
      reply.set_command_id(e.command_id());
      // Stored before it is sent: a client that saw the reply can never see the command run twice.
      if (!options_.remembered || options_.remembered(e)) store_.put(reply);
    }
  }
  return reply;
}

void RequestServer::answer(std::vector<zmq::message_t>& frames, const Handler& handle, const Observer& observe) {
  // [identity, (empty delimiter from REQ), body]: the reply echoes all but the body.
  if (frames.size() < 2) return;         // an identity alone: nothing to answer
  zmq::message_t& body = frames.back();  // gets() is not const in cppzmq
  std::string peer = "?";
  try {
    peer = body.gets("Peer-Address");
  } catch (const zmq::error_t&) {
  }
  const pb::Reply reply = respond(body.data(), body.size(), peer, handle, observe);
  const std::string bytes = serialize(reply);
  for (size_t i = 0; i + 1 < frames.size(); ++i) socket_.send(frames[i], zmq::send_flags::sndmore);
  socket_.send(zmq::buffer(bytes), zmq::send_flags::none);
}

}  // namespace multiscope::net
