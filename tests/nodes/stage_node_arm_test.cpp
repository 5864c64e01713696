// The stage node's manipulator as a real process on loopback: the gripper's
// arm, jaws and wrist through RemoteManipulator and raw requests, their
// refusals, the watchdog stopping the arm of a silent client, Stop by device,
// and a node without a manipulator.
#include "multiscope/common/error.h"
#include "multiscope/nodes/remote_manipulator.h"
#include "multiscope/nodes/remote_stage.h"
#include "stage_node_fixture.h"

namespace multiscope::testing {
namespace {

pb::Envelope arm_move_to(double x_um, double y_um, double z_um, double speed_um_s = 0) {
  pb::Envelope e;
  pb::ArmMoveTo* m = e.mutable_arm_move_to();
  m->set_x_um(x_um);
  m->set_y_um(y_um);
  m->set_z_um(z_um);
  m->set_speed_um_s(speed_um_s);
  return e;
}

pb::Envelope stop_device(const std::string& device) {
  pb::Envelope e;
  e.mutable_stop()->set_reason("test");
  e.mutable_stop()->set_device(device);
  return e;
}

class StageNodeArmTest : public StageNodeTest {
 protected:
  nodes::RemoteManipulator remote(const std::string& name = "assembly") {
    return nodes::RemoteManipulator(client_options(name, client_keys_), rig::rig_preset("paper").manipulator);
  }
  void write_rig_without_manipulator() {
    write_rig("tcp://127.0.0.1:*", "tcp://127.0.0.1:*");
    auto j = nlohmann::json::parse(slurp(dir_ / "rig.json"));
    j["manipulator"]["driver"] = "none";
    std::ofstream(dir_ / "rig.json") << j.dump(2);
  }
};

TEST_F(StageNodeArmTest, ArmJawsAndWristMoveThroughTheNodeAndArePublished) {
  start_node();
  net::SubscriberOptions so;
  so.endpoint = telemetry_;
  so.topics = {"stage.arm"};
  net::Subscriber sub(context_, so);
  nodes::RemoteManipulator arm = remote();
  EXPECT_NEAR(arm.position().z_um, 3000, 0.01);  // the arm starts at the top of its travel
  stage::MoveRequest q;
  q.target = {150, -75.5, 2600};
  const stage::MoveResult moved = arm.move_to(q).get();
  ASSERT_EQ(moved.status, stage::MoveStatus::done) << moved.reason;
  EXPECT_NEAR(moved.position.x_um, 150, 0.01);
  EXPECT_NEAR(moved.position.z_um, 2600, 0.01);
  EXPECT_GT(moved.duration_s, 0.3);  // 400 um at 1 mm/s, and settling
  // The jaws and the wrist move at once, each to its own end.
  auto jaws = arm.set_jaws({320, 200, 10});
  auto wrist = arm.turn_wrist({-35, 45, 10});
  const stage::JawResult j = jaws.get();
  const stage::WristResult w = wrist.get();
  ASSERT_EQ(j.status, stage::MoveStatus::done) << j.reason;
  EXPECT_NEAR(j.width_um, 320, 0.01);
  EXPECT_FALSE(j.blocked);
  ASSERT_EQ(w.status, stage::MoveStatus::done) << w.reason;
  EXPECT_NEAR(w.angle_deg, -35, 0.01);
  EXPECT_NEAR(w.duration_s, 35.0 / 45, 0.1);
  EXPECT_NEAR(arm.jaw_width_um(), 320, 0.01);
  EXPECT_NEAR(arm.wrist_angle_deg(), -35, 0.01);
  EXPECT_FALSE(arm.moving() || arm.jaws_moving() || arm.wrist_moving());
  bool seen = false;
  for (int i = 0; i < 500 && !seen; ++i) {
    const auto m = sub.receive(5s);
    ASSERT_TRUE(m) << "no stage.arm telemetry";
    const pb::ArmState& a = m->message.arm_state();
    seen = std::abs(a.jaw_width_um() - 320) < 0.01 && std::abs(a.wrist_deg() + 35) < 0.01 &&
           std::abs(a.x_um() - 150) < 0.01;
  }
  EXPECT_TRUE(seen);
}

TEST_F(StageNodeArmTest, CommandsOutsideTheLimitsAreRefusedWithTheLimitAndNothingMoves) {
  start_node();
  auto c = client();
  const auto outside = c->request(arm_move_to(2500, 0, 2000));
  ASSERT_TRUE(outside);
  EXPECT_EQ(outside->code(), pb::REFUSED);
  EXPECT_NE(outside->reason().find("outside the travel"), std::string::npos) << outside->reason();
  const auto too_fast = c->request(arm_move_to(0, 0, 2000, 5000));
  ASSERT_TRUE(too_fast);
  EXPECT_EQ(too_fast->code(), pb::REFUSED);
  EXPECT_NE(too_fast->reason().find("above the limit"), std::string::npos) << too_fast->reason();
  nodes::RemoteManipulator arm = remote();
  const stage::JawResult wide = arm.set_jaws({1500, 0, 10}).get();
  EXPECT_EQ(wide.status, stage::MoveStatus::refused);
  EXPECT_NE(wide.reason.find("1500"), std::string::npos) << wide.reason;
  const stage::WristResult far = arm.turn_wrist({250, 0, 10}).get();
  EXPECT_EQ(far.status, stage::MoveStatus::refused);
  EXPECT_NE(far.reason.find("250"), std::string::npos) << far.reason;
  const auto status = c->request(move_status(outside->command_id()));
  ASSERT_TRUE(status && status->ok());
  EXPECT_EQ(status->move().state(), pb::MOVE_REFUSED);
  const pb::ArmState a = arm.state();
  EXPECT_NEAR(a.x_um(), 0, 1e-9);
  EXPECT_NEAR(a.z_um(), 3000, 1e-9);
  EXPECT_NEAR(a.wrist_deg(), 0, 1e-9);
  EXPECT_FALSE(a.moving() || a.jaws_moving() || a.wrist_moving());
  EXPECT_THROW(arm.set_velocity(1e6), InputError);
}

TEST_F(StageNodeArmTest, TheWatchdogStopsTheArmOfASilentClientAndLeavesTheStageMovingForAnother) {
  start_node();
  net::SubscriberOptions so;
  so.endpoint = telemetry_;
  so.topics = {"stage.watchdog"};
  net::Subscriber sub(context_, so);
  std::this_thread::sleep_for(200ms);  // a subscription takes a moment to reach the publisher
  // The stage's client polls its move (RemoteStage does, every 20 ms) and so keeps it alive.
  nodes::RemoteStage talkative(client_options("talkative", client_keys_), rig::rig_preset("paper").stage);
  stage::MoveRequest q;
  q.target = {0, 700, 0};
  q.speed_um_s = 500;  // 1.4 s
  auto stage_move = talkative.move_to(q);
  auto silent = client("silent");
  const auto descent = silent->request(arm_move_to(0, 0, 0, 100));  // 30 s down from the top
  ASSERT_TRUE(descent && descent->ok()) << (descent ? descent->reason() : "no reply");
  const auto watchdog = sub.receive(10s);
  ASSERT_TRUE(watchdog) << "no watchdog telemetry";
  const pb::WatchdogStop& w = watchdog->message.watchdog_stop();
  EXPECT_EQ(w.client(), "silent");
  EXPECT_EQ(w.device(), "arm");
  EXPECT_EQ(w.move_command_id(), descent->command_id());
  EXPECT_GT(w.silent_ms(), 200);
  EXPECT_LT(w.silent_ms(), 1000);  // within a few turns of the node's loop past the timeout
  auto observer = client("observer");
  const pb::MoveCompletion arm_end = wait_move(*observer, descent->command_id());
  EXPECT_EQ(arm_end.state(), pb::STOPPED);
  EXPECT_NE(arm_end.reason().find("watchdog"), std::string::npos) << arm_end.reason();
  EXPECT_GT(arm_end.arm().z_um(), 2800);  // stopped after at most a fraction of a second at 100 um/s
  EXPECT_FALSE(arm_end.arm().moving());
  const stage::MoveResult stage_end = stage_move.get();
  EXPECT_EQ(stage_end.status, stage::MoveStatus::done) << stage_end.reason;
  EXPECT_NEAR(stage_end.position.y_um, 700, 0.01);
  EXPECT_NE(node_log().find("stopped the arm: watchdog"), std::string::npos) << node_log();
}

TEST_F(StageNodeArmTest, StopNamesTheDeviceItStopsAndRefusesAnUnknownOne) {
  start_node();
  auto c = client();
  const auto stage_move = c->request(move_to(-2000, 0, 500));
  const auto arm_move = c->request(arm_move_to(0, 0, 500, 200));
  ASSERT_TRUE(stage_move && stage_move->ok() && arm_move && arm_move->ok());
  const auto bad = c->request(stop_device("gripper"));
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->code(), pb::BAD_ARGUMENT);
  EXPECT_NE(bad->reason().find("'gripper'"), std::string::npos) << bad->reason();
  const auto arm_stopped = c->request(stop_device("arm"));
  ASSERT_TRUE(arm_stopped && arm_stopped->ok());
  EXPECT_TRUE(arm_stopped->has_arm_state());
  EXPECT_EQ(wait_move(*c, arm_move->command_id()).state(), pb::STOPPED);
  EXPECT_TRUE(position(*c).moving());  // the stage moves on
  const auto all = c->request(stop_device(""));
  ASSERT_TRUE(all && all->ok());
  const pb::MoveCompletion stage_end = wait_move(*c, stage_move->command_id());
  EXPECT_EQ(stage_end.state(), pb::STOPPED);
  EXPECT_NE(stage_end.reason().find("stop from client 'test': test"), std::string::npos) << stage_end.reason();
}

TEST_F(StageNodeArmTest, ANodeWithoutAManipulatorRefusesItsCommandsByName) {
  write_rig_without_manipulator();
  start_node();
  auto c = client();
  const auto r = c->request(arm_move_to(0, 0, 2000));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code(), pb::UNKNOWN_PAYLOAD);
  EXPECT_NE(r->reason().find("no manipulator"), std::string::npos) << r->reason();
  const auto p = c->request(get_position());
  ASSERT_TRUE(p && p->ok());
  EXPECT_FALSE(p->has_arm_state());
  nodes::RemoteManipulator arm = remote();
  EXPECT_THROW(arm.position(), RuntimeFailure);
}

}  // namespace
}  // namespace multiscope::testing
