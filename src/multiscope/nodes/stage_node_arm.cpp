// The stage node's manipulator: the gripper's arm, jaws and wrist commands.
// Each is a move like the stage's (accepted as MOVING, ended in its
// MoveCompletion, refused with the manipulator's reason, watched by the
// watchdog), one at a time per part, so the jaws may close while the arm
// holds still and the wrist may turn during the arm's approach.
#include <memory>

#include "multiscope/nodes/move_states.h"
#include "multiscope/nodes/stage_node.h"

namespace multiscope::nodes {

namespace pb = net::pb;

namespace {
// Polls a future of the manipulator: nothing while it runs, then the
// completion `fill` makes of its result.
template <class Result, class Fill>
std::function<std::optional<pb::MoveCompletion>()> poll_of(std::future<Result> f, Fill fill) {
  auto result = std::make_shared<std::future<Result>>(std::move(f));
  return [result, fill]() -> std::optional<pb::MoveCompletion> {
    if (result->wait_for(std::chrono::seconds(0)) != std::future_status::ready) return std::nullopt;
    const Result r = result->get();
    pb::MoveCompletion c;
    c.set_state(move_state_of(r.status));
    c.set_reason(r.reason);
    c.set_duration_s(r.duration_s);
    fill(r, c);
    return c;
  };
}
}  // namespace

pb::ArmState StageNode::arm_message() const {
  pb::ArmState a;
  if (!arm_) return a;
  const stage::StagePosition p = arm_->position();
  a.set_x_um(p.x_um);
  a.set_y_um(p.y_um);
  a.set_z_um(p.z_um);
  a.set_moving(arm_->moving());
  a.set_velocity_um_s(arm_->velocity());
  a.set_jaw_width_um(arm_->jaw_width_um());
  a.set_jaws_moving(arm_->jaws_moving());
  a.set_wrist_deg(arm_->wrist_angle_deg());
  a.set_wrist_moving(arm_->wrist_moving());
  a.set_clock_s(arm_sim_ ? arm_sim_->clock_s() : std::chrono::duration<double>(Clock::now() - started_).count());
  return a;
}

pb::Reply StageNode::handle_arm(const pb::Envelope& e) {
  if (!arm_)
    return net::error_reply(e.command_id(), pb::UNKNOWN_PAYLOAD,
                            "this stage node has no manipulator (the rig's manipulator.driver is none)");
  const double timeout_default = options_.default_move_timeout_s;
  // The state at the end comes from the node when the poll runs: the future's result is where it ended.
  auto with_arm = [this](pb::MoveCompletion& c) { *c.mutable_arm() = arm_message(); };
  if (e.has_arm_move_to()) {
    const pb::ArmMoveTo& m = e.arm_move_to();
    stage::MoveRequest r;
    r.target = {m.x_um(), m.y_um(), m.z_um()};
    r.speed_um_s = m.speed_um_s();
    r.timeout_s = m.timeout_s() > 0 ? m.timeout_s() : timeout_default;
    return start_move(e, "arm",
                      poll_of(arm_->move_to(r), [with_arm](const stage::MoveResult& res, pb::MoveCompletion& c) {
                        with_arm(c);
                        c.mutable_arm()->set_x_um(res.position.x_um);
                        c.mutable_arm()->set_y_um(res.position.y_um);
                        c.mutable_arm()->set_z_um(res.position.z_um);
                      }));
  }
  if (e.has_set_jaws()) {
    stage::JawRequest r;
    r.width_um = e.set_jaws().width_um();
    r.speed_um_s = e.set_jaws().speed_um_s();
    if (e.set_jaws().timeout_s() > 0) r.timeout_s = e.set_jaws().timeout_s();
    return start_move(e, "jaws",
                      poll_of(arm_->set_jaws(r), [with_arm](const stage::JawResult& res, pb::MoveCompletion& c) {
                        with_arm(c);
                        c.mutable_arm()->set_jaw_width_um(res.width_um);
                        c.set_blocked(res.blocked);
                      }));
  }
  stage::WristRequest r;
  r.angle_deg = e.turn_wrist().angle_deg();
  r.speed_deg_s = e.turn_wrist().speed_deg_s();
  if (e.turn_wrist().timeout_s() > 0) r.timeout_s = e.turn_wrist().timeout_s();
  return start_move(e, "wrist",
                    poll_of(arm_->turn_wrist(r), [with_arm](const stage::WristResult& res, pb::MoveCompletion& c) {
                      with_arm(c);
                      c.mutable_arm()->set_wrist_deg(res.angle_deg);
                    }));
}

}  // namespace multiscope::nodes
