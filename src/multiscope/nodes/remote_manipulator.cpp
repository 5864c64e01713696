#include "multiscope/nodes/remote_manipulator.h"

#include <cmath>
#include <memory>

#include "multiscope/common/error.h"

namespace multiscope::nodes {

namespace pb = net::pb;

namespace {
// A promise for the result type and the Finish that fills it from a completion.
template <class Result, class Make>
std::pair<std::future<Result>, RemoteMotions::Finish> finish_into(Make make) {
  auto done = std::make_shared<std::promise<Result>>();
  std::future<Result> f = done->get_future();
  return {std::move(f), [done, make](const pb::MoveCompletion& c) { done->set_value(make(c)); }};
}
}  // namespace

RemoteManipulator::RemoteManipulator(net::RequestClientOptions options, stage::StageTravel limits,
                                     stage::JawLimits jaws, stage::WristLimits wrist, double poll_ms)
    : limits_(limits),
      jaw_limits_(jaws),
      wrist_limits_(wrist),
      velocity_um_s_(limits.max_speed_um_s),
      motions_(std::move(options), poll_ms) {}

pb::ArmState RemoteManipulator::state() const {
  pb::Envelope e;
  e.mutable_get_position();
  const pb::Reply r = motions_.call(std::move(e));
  if (!r.ok()) net::throw_reply_error(r, "stage node");
  if (!r.has_arm_state())
    throw RuntimeFailure("stage node " + motions_.options().endpoint +
                         " has no manipulator (its rig's manipulator.driver is none)");
  return r.arm_state();
}

stage::StagePosition RemoteManipulator::position() const {
  const pb::ArmState a = state();
  return {a.x_um(), a.y_um(), a.z_um()};
}

void RemoteManipulator::set_velocity(double um_s) {
  if (!(um_s > 0) || um_s > limits_.max_speed_um_s)
    throw InputError("manipulator velocity " + std::to_string(um_s) + " um/s is outside (0, " +
                     std::to_string(limits_.max_speed_um_s) + "]");
  velocity_um_s_ = um_s;
}

std::future<stage::MoveResult> RemoteManipulator::move_to(const stage::MoveRequest& q) {
  pb::Envelope e;
  pb::ArmMoveTo* m = e.mutable_arm_move_to();
  m->set_x_um(q.target.x_um);
  m->set_y_um(q.target.y_um);
  m->set_z_um(q.target.z_um);
  m->set_speed_um_s(q.speed_um_s > 0 ? q.speed_um_s : velocity_um_s_);
  m->set_timeout_s(q.timeout_s);
  auto [f, finish] = finish_into<stage::MoveResult>([](const pb::MoveCompletion& c) {
    return stage::MoveResult{
        move_status_of(c.state()), c.reason(), {c.arm().x_um(), c.arm().y_um(), c.arm().z_um()}, c.duration_s()};
  });
  motions_.start(std::move(e), "arm", std::move(finish));
  return std::move(f);
}

std::future<stage::MoveResult> RemoteManipulator::home() {
  stage::MoveRequest q;
  q.target = {0, 0, limits_.z_max_um};
  return move_to(q);
}

void RemoteManipulator::stop(const std::string& why) {
  pb::Envelope e;
  e.mutable_stop()->set_reason(why);
  e.mutable_stop()->set_device("arm");
  const pb::Reply r = motions_.call(std::move(e));
  if (!r.ok()) net::throw_reply_error(r, "stage node");
}

std::future<stage::JawResult> RemoteManipulator::set_jaws(const stage::JawRequest& q) {
  pb::Envelope e;
  e.mutable_set_jaws()->set_width_um(q.width_um);
  e.mutable_set_jaws()->set_speed_um_s(q.speed_um_s);
  e.mutable_set_jaws()->set_timeout_s(q.timeout_s);
  auto [f, finish] = finish_into<stage::JawResult>([](const pb::MoveCompletion& c) {
    return stage::JawResult{move_status_of(c.state()), c.reason(), c.arm().jaw_width_um(), c.blocked(), c.duration_s()};
  });
  motions_.start(std::move(e), "jaws", std::move(finish));
  return std::move(f);
}

std::future<stage::WristResult> RemoteManipulator::turn_wrist(const stage::WristRequest& q) {
  pb::Envelope e;
  e.mutable_turn_wrist()->set_angle_deg(q.angle_deg);
  e.mutable_turn_wrist()->set_speed_deg_s(q.speed_deg_s);
  e.mutable_turn_wrist()->set_timeout_s(q.timeout_s);
  auto [f, finish] = finish_into<stage::WristResult>([](const pb::MoveCompletion& c) {
    return stage::WristResult{move_status_of(c.state()), c.reason(), c.arm().wrist_deg(), c.duration_s()};
  });
  motions_.start(std::move(e), "wrist", std::move(finish));
  return std::move(f);
}

}  // namespace multiscope::nodes
