// The simulated gripper across the nodes, as real processes: the stage node
// keeps the simulator's gripping world beside its simulated stage and
// manipulator (jaws that close on a part stop on it, a held part moves with
// the arm, and it publishes the world on "stage.world"); the vision node
// renders that world, so the tracker sees the part where the gripper put it.
#include "multiscope/nodes/remote_manipulator.h"
#include "nodes_fixture.h"

namespace multiscope::testing {
namespace {

class GripperWorldTest : public NodesTest {
 protected:
  // Moves the arm and waits until it is still there; the move's end.
  static stage::MoveResult arm_to(nodes::RemoteManipulator& arm, double x_um, double y_um, double z_um) {
    stage::MoveRequest q;
    q.target = {x_um, y_um, z_um};
    return arm.move_to(q).get();
  }
  // The newest "stage.world" within a few seconds.
  std::optional<pb::SimWorld> world(net::Subscriber& sub) {
    std::optional<pb::SimWorld> last;
    const auto until = std::chrono::steady_clock::now() + 3s;
    while (std::chrono::steady_clock::now() < until) {
      auto m = sub.receive(200ms);
      if (!m) {
        if (last) break;
        continue;
      }
      last = m->message.sim_world();
      if (m->message.sim_world().events_size() > 0)
        for (const auto& e : m->message.sim_world().events()) events_.push_back(e);
    }
    return last;
  }
  std::vector<std::string> events_;
};

std::optional<pb::TargetState> tracked_target(net::RequestClient& c) {
  pb::Envelope e;
  e.mutable_list_targets();
  const auto r = c.request(e);
  if (!r || !r->ok() || r->targets().targets_size() == 0) return std::nullopt;
  const pb::TargetState& t = r->targets().targets(0);
  return t.tracked() ? std::optional<pb::TargetState>(t) : std::nullopt;
}

// Waits until the vision node tracks its target within 5 um of (x, y).
std::optional<pb::TargetState> tracked_near(net::RequestClient& c, double x_um, double y_um) {
  std::optional<pb::TargetState> t;
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (std::chrono::steady_clock::now() < until) {
    t = tracked_target(c);
    if (t && std::hypot(t->x_um() - x_um, t->y_um() - y_um) < 5) return t;
    std::this_thread::sleep_for(100ms);
  }
  return t;
}

TEST_F(GripperWorldTest, ThePartGrippedByTheNodesArmMovesAndTheVisionNodeSeesItWhereItWasPut) {
  // The default IC (1200 x 600 um body, leads to 760 um, top 300 um) at the plate's origin.
  start_node({"--gripper", "--place", "0,0,0"});
  start_vision("0,0,0", {"--gripper"});
  net::SubscriberOptions so;
  so.endpoint = telemetry_;
  so.topics = {"stage.world"};
  net::Subscriber sub(context_, so);
  auto vc = vision_client();
  pb::Envelope add;
  add.mutable_add_target()->set_part("IC");
  const auto added = vc->request(add);
  ASSERT_TRUE(added && added->ok()) << (added ? added->reason() : "no reply");
  const auto seen = tracked_near(*vc, 0, 0);
  ASSERT_TRUE(seen) << vision_log();
  ASSERT_LT(std::hypot(seen->x_um(), seen->y_um()), 5);

  // Parked: the jaws' tips at (1200, -1950) um, 650 um up (the mount puts arm z 0 at world z -1000).
  std::optional<pb::SimWorld> w = world(sub);
  ASSERT_TRUE(w && w->has_gripper());
  EXPECT_NEAR(w->gripper().x_um(), 1200, 1e-6);
  EXPECT_NEAR(w->gripper().z_um(), 650, 1e-6);
  nodes::RemoteManipulator arm(client_options("assembly", client_keys_), rig::rig_preset("paper").manipulator);
  ASSERT_EQ(arm.set_jaws({960, 0, 10}).get().status, stage::MoveStatus::done);
  // Over the part with the tips 700 um past its centre along x, then down to 150 um: between the leads' top
  // (100 um) and the body's (300 um), the jaws wide open around it.
  ASSERT_EQ(arm_to(arm, 700, 0, 1650).status, stage::MoveStatus::done);
  ASSERT_EQ(arm_to(arm, 700, 0, 1150).status, stage::MoveStatus::done);
  const stage::JawResult grip = arm.set_jaws({300, 0, 10}).get();
  EXPECT_EQ(grip.status, stage::MoveStatus::done) << grip.reason;
  EXPECT_TRUE(grip.blocked);
  EXPECT_NEAR(grip.width_um, 600, 1);  // on the body
  // Lift, carry 500 um along x and 500 along y, lower and let go.
  ASSERT_EQ(arm_to(arm, 700, 0, 1450).status, stage::MoveStatus::done);
  ASSERT_EQ(arm_to(arm, 1200, 500, 1450).status, stage::MoveStatus::done);
  w = world(sub);
  ASSERT_TRUE(w && w->parts_size() == 1);
  EXPECT_TRUE(w->parts(0).held());
  EXPECT_NEAR(w->parts(0).x_um(), 500, 1e-6);
  EXPECT_NEAR(w->parts(0).y_um(), 500, 1e-6);
  EXPECT_NEAR(w->parts(0).z_um(), 300, 1e-6);
  ASSERT_EQ(arm_to(arm, 1200, 500, 1150).status, stage::MoveStatus::done);
  ASSERT_EQ(arm.set_jaws({960, 0, 10}).get().status, stage::MoveStatus::done);
  ASSERT_EQ(arm_to(arm, 1200, 500, 1650).status, stage::MoveStatus::done);
  w = world(sub);
  ASSERT_TRUE(w && w->parts_size() == 1);
  EXPECT_FALSE(w->parts(0).held());
  EXPECT_NEAR(w->parts(0).z_um(), 0, 1e-6);
  const std::string all = [&] {
    std::string s;
    for (const auto& e : events_) s += e + "; ";
    return s;
  }();
  EXPECT_NE(all.find("grasped part 0"), std::string::npos) << all;
  EXPECT_NE(all.find("released part 0"), std::string::npos) << all;
  EXPECT_NE(node_log().find("world: grasped part 0"), std::string::npos);
  // The vision node renders the world: the tracker finds the part where it was put.
  const auto moved = tracked_near(*vc, 500, 500);
  ASSERT_TRUE(moved) << vision_log();
  EXPECT_NEAR(moved->x_um(), 500, 5);
  EXPECT_NEAR(moved->y_um(), 500, 5);
}

TEST_F(GripperWorldTest, TheGripperNeedsTheSimulatedDevices) {
  auto j = nlohmann::json::parse(slurp(dir_ / "rig.json"));
  j["manipulator"]["driver"] = "none";
  std::ofstream(dir_ / "rig.json") << j.dump(2);
  const CliResult r = run_cli({"node", "stage", "--rig", (dir_ / "rig.json").string(), "--state",
                               (dir_ / "state").string(), "--gripper", "--json"},
                              dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--gripper"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace multiscope::testing
