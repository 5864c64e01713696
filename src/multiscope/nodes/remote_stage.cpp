#include "multiscope/nodes/remote_stage.h"

#include <chrono>

#include "multiscope/common/error.h"

namespace multiscope::nodes {

namespace pb = net::pb;

namespace {
stage::MoveStatus to_status(pb::MoveState s) {
  switch (s) {
    case pb::DONE:
      return stage::MoveStatus::done;
    case pb::MOVE_REFUSED:
      return stage::MoveStatus::refused;
    case pb::TIMED_OUT:
      return stage::MoveStatus::timed_out;
    default:
      return stage::MoveStatus::stopped;
  }
}

stage::MoveResult result_of(stage::MoveStatus s, const std::string& why, const pb::StagePosition& p, double d = 0) {
  return {s, why, {p.x_um(), p.y_um(), p.z_um()}, d};
}

std::future<stage::MoveResult> ready(stage::MoveResult r) {
  std::promise<stage::MoveResult> p;
  p.set_value(std::move(r));
  return p.get_future();
}
}  // namespace

RemoteStage::RemoteStage(net::RequestClientOptions options, stage::StageTravel limits, double poll_ms)
    : limits_(limits), poll_ms_(poll_ms) {
  if (!(poll_ms_ > 0)) throw InputError("remote stage: poll_ms must be positive");
  client_ = std::make_unique<net::RequestClient>(context_, std::move(options));
  poller_ = std::thread([this] { poll_loop(); });
}

RemoteStage::~RemoteStage() {
  quit_ = true;
  poller_.join();
  std::lock_guard<std::mutex> lock(mu_);
  if (pending_) pending_->done.set_value({stage::MoveStatus::stopped, "remote stage closed", {}, 0});
  client_.reset();
}

pb::Reply RemoteStage::call(pb::Envelope e) const {
  return net::require_reply(client_->request(std::move(e)), client_->options());
}

std::future<stage::MoveResult> RemoteStage::start(pb::Envelope e) {
  std::lock_guard<std::mutex> lock(mu_);
  e.set_command_id(net::new_command_id());
  const std::string id = e.command_id();
  const std::optional<pb::Reply> r = client_->request(std::move(e));
  if (!r)
    return ready({stage::MoveStatus::refused, "stage node " + client_->options().endpoint + " did not answer", {}, 0});
  if (!r->ok()) return ready(result_of(stage::MoveStatus::refused, r->reason(), r->move().position()));
  // The node ends the running move when a new one starts; so does its future here.
  if (pending_) pending_->done.set_value({stage::MoveStatus::stopped, "superseded by a new move", {}, 0});
  pending_.emplace();
  pending_->command_id = id;
  return pending_->done.get_future();
}

std::future<stage::MoveResult> RemoteStage::move_to(const stage::MoveRequest& q) {
  pb::Envelope e;
  pb::MoveTo* m = e.mutable_move_to();
  m->set_x_um(q.target.x_um);
  m->set_y_um(q.target.y_um);
  m->set_z_um(q.target.z_um);
  m->set_speed_um_s(q.speed_um_s);
  m->set_timeout_s(q.timeout_s);
  return start(std::move(e));
}

std::future<stage::MoveResult> RemoteStage::home() {
  pb::Envelope e;
  e.mutable_home();
  return start(std::move(e));
}

void RemoteStage::stop(const std::string& why) {
  pb::Envelope e;
  e.mutable_stop()->set_reason(why);
  std::lock_guard<std::mutex> lock(mu_);
  call(std::move(e));
}

void RemoteStage::set_velocity(double um_s) {
  pb::Envelope e;
  e.mutable_set_velocity()->set_speed_um_s(um_s);
  std::lock_guard<std::mutex> lock(mu_);
  const pb::Reply r = call(std::move(e));
  if (!r.ok()) net::throw_reply_error(r, "stage node");
}

pb::StagePosition RemoteStage::position_message() const {
  pb::Envelope e;
  e.mutable_get_position();
  std::lock_guard<std::mutex> lock(mu_);
  const pb::Reply r = call(std::move(e));
  if (!r.ok()) net::throw_reply_error(r, "stage node");
  return r.position();
}

double RemoteStage::velocity() const { return position_message().velocity_um_s(); }

stage::StagePosition RemoteStage::position() const {
  const pb::StagePosition p = position_message();
  return {p.x_um(), p.y_um(), p.z_um()};
}

bool RemoteStage::moving() const { return position_message().moving(); }

void RemoteStage::poll_loop() {
  while (!quit_) {
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(poll_ms_));
    std::lock_guard<std::mutex> lock(mu_);
    if (!pending_) continue;
    pb::Envelope e;
    e.mutable_get_move_status()->set_move_command_id(pending_->command_id);
    const std::optional<pb::Reply> r = client_->request(std::move(e));
    if (!r) {
      pending_->done.set_value(
          {stage::MoveStatus::stopped, "stage node " + client_->options().endpoint + " stopped answering", {}, 0});
      pending_.reset();
      continue;
    }
    if (!r->ok()) {  // UNKNOWN_MOVE: the node restarted and lost the move
      pending_->done.set_value({stage::MoveStatus::stopped, "stage node: " + r->reason(), {}, 0});
      pending_.reset();
      continue;
    }
    const pb::MoveCompletion& c = r->move();
    if (c.state() == pb::MOVING) continue;
    pending_->done.set_value(result_of(to_status(c.state()), c.reason(), c.position(), c.duration_s()));
    pending_.reset();
  }
}

}  // namespace multiscope::nodes
