#include "multiscope/nodes/remote_motions.h"

#include <chrono>

#include "multiscope/common/error.h"

namespace multiscope::nodes {

namespace pb = net::pb;

pb::MoveCompletion local_completion(pb::MoveState state, const std::string& reason) {
  pb::MoveCompletion c;
  c.set_state(state);
  c.set_reason(reason);
  return c;
}

RemoteMotions::RemoteMotions(net::RequestClientOptions options, double poll_ms) : poll_ms_(poll_ms) {
  if (!(poll_ms_ > 0)) throw InputError("remote stage: poll_ms must be positive");
  client_ = std::make_unique<net::RequestClient>(context_, std::move(options));
  poller_ = std::thread([this] { poll_loop(); });
}

RemoteMotions::~RemoteMotions() {
  quit_ = true;
  poller_.join();
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& [part, p] : pending_) p.finish(local_completion(pb::STOPPED, "remote " + part + " closed"));
  pending_.clear();
  client_.reset();
}

pb::Reply RemoteMotions::call(pb::Envelope e) const {
  std::lock_guard<std::mutex> lock(mu_);
  return net::require_reply(client_->request(std::move(e)), client_->options());
}

void RemoteMotions::start(pb::Envelope e, const std::string& part, Finish finish) {
  std::lock_guard<std::mutex> lock(mu_);
  e.set_command_id(net::new_command_id());
  const std::string id = e.command_id();
  const std::optional<pb::Reply> r = client_->request(std::move(e));
  if (!r) return finish(local_completion(pb::MOVE_REFUSED, "stage node " + options().endpoint + " did not answer"));
  if (!r->ok()) {
    pb::MoveCompletion c = r->move();
    c.set_state(pb::MOVE_REFUSED);
    c.set_reason(r->reason());
    return finish(c);
  }
  // The node ends the running move of this part when a new one starts; so does its future here.
  const auto it = pending_.find(part);
  if (it != pending_.end()) it->second.finish(local_completion(pb::STOPPED, "superseded by a new move"));
  pending_[part] = Pending{id, std::move(finish)};
}

void RemoteMotions::poll_once() {
  for (auto it = pending_.begin(); it != pending_.end();) {
    pb::Envelope e;
    e.mutable_get_move_status()->set_move_command_id(it->second.command_id);
    const std::optional<pb::Reply> r = client_->request(std::move(e));
    if (r && r->ok() && r->move().state() == pb::MOVING) {
      ++it;
      continue;
    }
    if (!r)
      it->second.finish(local_completion(pb::STOPPED, "stage node " + options().endpoint + " stopped answering"));
    else if (!r->ok())  // UNKNOWN_MOVE: the node restarted and lost the move
      it->second.finish(local_completion(pb::STOPPED, "stage node: " + r->reason()));
    else
      it->second.finish(r->move());
    it = pending_.erase(it);
  }
}

void RemoteMotions::poll_loop() {
  while (!quit_) {
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(poll_ms_));
    std::lock_guard<std::mutex> lock(mu_);
    poll_once();
  }
}

}  // namespace multiscope::nodes
