#include "multiscope/net/zap_handler.h"

#include <vector>

namespace multiscope::net {

ZapHandler::ZapHandler(zmq::context_t& context, std::set<std::string> authorised, LogFn log)
    : socket_(context, zmq::socket_type::rep), authorised_(std::move(authorised)), log_(std::move(log)) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.bind("inproc://zeromq.zap.01");
  thread_ = std::thread([this] { serve(); });
}

ZapHandler::~ZapHandler() {
  stop_ = true;
  thread_.join();
}

void ZapHandler::serve() {
  while (!stop_) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    try {
      if (zmq::poll(&item, 1, std::chrono::milliseconds(50)) == 0) continue;
      std::vector<zmq::message_t> frames;
      while (true) {
        frames.emplace_back();
        if (!socket_.recv(frames.back(), zmq::recv_flags::none)) break;
        if (!frames.back().more()) break;
      }
      // version, request id, domain, address, identity, mechanism, credentials...
      const std::string version = frames.size() > 0 ? frames[0].to_string() : "";
      const std::string request_id = frames.size() > 1 ? frames[1].to_string() : "";
      const std::string address = frames.size() > 3 ? frames[3].to_string() : "";
      const std::string mechanism = frames.size() > 5 ? frames[5].to_string() : "";
      std::string key_z85;
      if (mechanism == "CURVE" && frames.size() > 6 && frames[6].size() == 32) {
        char z85[41];
        zmq_z85_encode(z85, static_cast<const uint8_t*>(frames[6].data()), 32);
        key_z85.assign(z85, 40);
      }
      const bool ok = version == "1.0" && !key_z85.empty() && authorised_.count(key_z85) > 0;
      if (ok)
        ++accepted_;
      else {
        ++refused_;
        if (log_)
          log_("refused a " + (mechanism.empty() ? std::string("?") : mechanism) + " client from " + address +
               (key_z85.empty() ? std::string("") : " with key " + key_z85) + ": not an authorised client key");
      }
      const std::string status = ok ? "200" : "400", text = ok ? "OK" : "client key not authorised";
      socket_.send(zmq::buffer(std::string("1.0")), zmq::send_flags::sndmore);
      socket_.send(zmq::buffer(request_id), zmq::send_flags::sndmore);
      socket_.send(zmq::buffer(status), zmq::send_flags::sndmore);
      socket_.send(zmq::buffer(text), zmq::send_flags::sndmore);
      socket_.send(zmq::buffer(ok ? key_z85 : std::string()), zmq::send_flags::sndmore);
      socket_.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::none);
    } catch (const zmq::error_t& e) {
      if (e.num() == ETERM) return;
      if (e.num() != EINTR && log_) log_(std::string("authentication handler: ") + e.what());
    }
  }
}

}  // namespace multiscope::net
