#include "multiscope/nodes/remote_stage.h"

#include <memory>

#include "multiscope/common/error.h"

namespace multiscope::nodes {

namespace pb = net::pb;

RemoteStage::RemoteStage(net::RequestClientOptions options, stage::StageTravel limits, double poll_ms)
    : limits_(limits), motions_(std::move(options), poll_ms) {}

std::future<stage::MoveResult> RemoteStage::start(pb::Envelope e) {
  auto done = std::make_shared<std::promise<stage::MoveResult>>();
  std::future<stage::MoveResult> f = done->get_future();
  motions_.start(std::move(e), "stage", [done](const pb::MoveCompletion& c) {
    const pb::StagePosition& p = c.position();
    done->set_value({move_status_of(c.state()), c.reason(), {p.x_um(), p.y_um(), p.z_um()}, c.duration_s()});
  });
  return f;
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
  e.mutable_stop()->set_device("stage");
  motions_.call(std::move(e));
}

void RemoteStage::stop_all(const std::string& why) {
  pb::Envelope e;
  e.mutable_stop()->set_reason(why);  // no device: every one the node serves
  motions_.call(std::move(e));
}

void RemoteStage::set_velocity(double um_s) {
  pb::Envelope e;
  e.mutable_set_velocity()->set_speed_um_s(um_s);
  const pb::Reply r = motions_.call(std::move(e));
  if (!r.ok()) net::throw_reply_error(r, "stage node");
}

pb::StagePosition RemoteStage::position_message() const {
  pb::Envelope e;
  e.mutable_get_position();
  const pb::Reply r = motions_.call(std::move(e));
  if (!r.ok()) net::throw_reply_error(r, "stage node");
  return r.position();
}

double RemoteStage::velocity() const { return position_message().velocity_um_s(); }

stage::StagePosition RemoteStage::position() const {
  const pb::StagePosition p = position_message();
  return {p.x_um(), p.y_um(), p.z_um()};
}

bool RemoteStage::moving() const { return position_message().moving(); }

}  // namespace multiscope::nodes
