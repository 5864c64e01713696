// The operator page's gamepad as the operator node's master: its samples
// arrive as MasterInput requests (what the web node relays), and the
// operator node applies its dead-man rule and input timeout to them as to a
// master of its own. Real processes: a stage node with the simulated
// manipulator and an operator node with --master page.
#include "multiscope/nodes/relayed_master.h"

#include <cmath>

#include "nodes_fixture.h"

namespace multiscope::testing {
namespace {

// In process: what reaches the operator node's turn from the samples since the last.
TEST(RelayedMaster, KeepsPressesBetweenPollsAndIgnoresLateSamples) {
  multiscope::nodes::RelayedMaster m({true, 1000});
  EXPECT_FALSE(m.poll());  // nothing sent: silence, which the dead-man rule counts
  pb::MasterInput in;
  in.set_scale_um_s(300);
  in.set_seq(10);
  in.set_take_over(true);
  EXPECT_EQ(m.offer(in), "");
  in.set_seq(11);
  in.set_take_over(false);
  in.set_vx(-0.25);
  in.set_dead_man(true);
  in.set_device("arm");
  EXPECT_EQ(m.offer(in), "");
  std::optional<multiscope::nodes::MasterSample> s = m.poll();
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->take_over);  // pressed in the first sample, not lost to the second
  EXPECT_EQ(s->velocity_mm_s.x, -0.25);
  EXPECT_TRUE(s->dead_man);
  EXPECT_EQ(s->target, multiscope::nodes::MasterTarget::arm);
  EXPECT_EQ(s->scale_um_per_mm, 300);
  EXPECT_FALSE(m.poll());
  bool ignored = false;
  in.set_seq(11);  // a retry or an overtaken request
  EXPECT_EQ(m.offer(in, &ignored), "");
  EXPECT_TRUE(ignored);
  EXPECT_FALSE(m.poll());
  EXPECT_EQ(m.last_seq(), 11u);
  multiscope::nodes::RelayedMaster no_arm({false, 1000});
  EXPECT_NE(no_arm.offer(in).find("no manipulator"), std::string::npos);
}

class RelayedMasterTest : public NodesTest {
 protected:
  void SetUp() override {
    NodesTest::SetUp();
    start_node();
    start_operator("", "", "page");
    op_client_ = operator_client();
    observer_ = client("observer");
  }

  static pb::Envelope sample(double vx, double vy, double vz, bool dead_man, const std::string& device = "stage") {
    pb::Envelope e;
    pb::MasterInput* in = e.mutable_master_input();
    in->set_vx(vx), in->set_vy(vy), in->set_vz(vz);
    in->set_dead_man(dead_man);
    in->set_device(device);
    in->set_scale_um_s(200);
    in->set_source("test pad");
    return e;
  }

  // One sample with the next seq; the operator node's status.
  pb::OperatorStatus send(pb::Envelope e) {
    e.mutable_master_input()->set_seq(++seq_);
    const auto r = op_client_->request(e);
    EXPECT_TRUE(r && r->ok()) << (r ? r->reason() : "no reply");
    return r ? r->operator_status() : pb::OperatorStatus{};
  }
  // Samples every 40 ms for `seconds`, as the page sends them.
  pb::OperatorStatus feed(double seconds, const pb::Envelope& e) {
    pb::OperatorStatus s;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      s = send(e);
      std::this_thread::sleep_for(40ms);
    }
    return s;
  }
  pb::Reply position_reply() {
    const auto r = observer_->request(get_position());
    EXPECT_TRUE(r && r->ok());
    return r ? *r : pb::Reply{};
  }
  // The stage and the arm at rest, and where.
  pb::Reply settled() {
    pb::Reply r = position_reply();
    for (int i = 0; i < 400 && (r.position().moving() || r.arm_state().moving()); ++i)
      std::this_thread::sleep_for(5ms), r = position_reply();
    EXPECT_FALSE(r.position().moving());
    EXPECT_FALSE(r.arm_state().moving());
    return r;
  }
  pb::Reply refused(pb::Envelope e) {
    e.mutable_master_input()->set_seq(++seq_);
    const auto r = op_client_->request(e);
    EXPECT_TRUE(r && !r->ok());
    return r ? *r : pb::Reply{};
  }

  std::unique_ptr<net::RequestClient> op_client_, observer_;
  std::uint64_t seq_ = 1000;
};

TEST_F(RelayedMasterTest, TheGamepadDrivesTheStageAndTheArmUnderTheDeadManRule) {
  // Before the take-over the stick moves nothing.
  pb::OperatorStatus s = feed(0.4, sample(1, 0, 0, true));
  EXPECT_FALSE(s.in_control());
  EXPECT_EQ(s.master(), "the operator page's master (relayed)");
  EXPECT_EQ(s.input_source(), "test pad");
  EXPECT_EQ(settled().position().x_um(), 0);

  pb::Envelope take = sample(0, 0, 0, false);
  take.mutable_master_input()->set_take_over(true);
  send(take);
  ASSERT_TRUE(wait_event("take_over"));
  // A second at full stick, 200 um/s: the stage follows in x.
  s = feed(1.0, sample(1, 0, 0, true));
  EXPECT_TRUE(s.in_control());
  EXPECT_TRUE(s.moving());
  EXPECT_EQ(s.device(), "stage");
  EXPECT_NEAR(s.vx_um_s(), 200, 1e-9);
  // The enabling button released: the stage stops and stays.
  feed(0.3, sample(1, 0, 0, false));
  const auto released = wait_event("stop");
  ASSERT_TRUE(released);
  EXPECT_NE(released->find("enabling button was released"), std::string::npos) << *released;
  const pb::Reply a = settled();
  EXPECT_GT(a.position().x_um(), 100);
  EXPECT_LT(a.position().x_um(), 300);
  feed(0.3, sample(1, 0, 0, false));
  EXPECT_NEAR(settled().position().x_um(), a.position().x_um(), 1e-6);

  // The page falls silent mid-motion (closed, unplugged): the input timeout stops the stage.
  feed(0.5, sample(0, 1, 0, true));
  ASSERT_TRUE(wait_event("moving"));
  const auto silent = wait_event("stop");
  ASSERT_TRUE(silent);
  EXPECT_NE(silent->find("no input from the master"), std::string::npos) << *silent;
  const pb::Reply b = settled();
  EXPECT_GT(b.position().y_um(), 40);
  // A late sample, overtaken by a newer one, is ignored: nothing moves.
  pb::Envelope late = sample(1, 1, 0, true);
  late.mutable_master_input()->set_seq(seq_ - 5);
  const auto r = op_client_->request(late);
  ASSERT_TRUE(r && r->ok());
  EXPECT_EQ(r->operator_status().input_seq(), seq_);
  std::this_thread::sleep_for(300ms);
  EXPECT_NEAR(settled().position().x_um(), b.position().x_um(), 1e-6);

  // The arm (parked at the top of its travel): the right stick lowers it and
  // the left one moves it in x; the stage stays where it is.
  const double arm_z0 = b.arm_state().z_um(), arm_x0 = b.arm_state().x_um();
  s = feed(0.8, sample(0.5, 0, -1, true, "arm"));
  EXPECT_EQ(s.device(), "arm");
  ASSERT_TRUE(wait_event("device"));
  feed(0.2, sample(0, 0, 0, false, "arm"));
  const pb::Reply c = settled();
  EXPECT_LT(c.arm_state().z_um(), arm_z0 - 60);
  EXPECT_GT(c.arm_state().x_um(), arm_x0 + 30);
  EXPECT_NEAR(c.position().x_um(), b.position().x_um(), 1e-6);
  EXPECT_NEAR(c.position().y_um(), b.position().y_um(), 1e-6);

  pb::Envelope hand = sample(0, 0, 0, false);
  hand.mutable_master_input()->set_hand_back(true);
  s = send(hand);
  ASSERT_TRUE(wait_event("hand_back"));
  EXPECT_FALSE(feed(0.1, sample(0, 0, 0, false)).in_control());
  for (const auto& [id, who] : executed_moves()) EXPECT_EQ(who, "operator");
  EXPECT_NE(node_log().find("executing arm_move_to"), std::string::npos);
}

TEST_F(RelayedMasterTest, BadSamplesAreRefusedByNameAndMoveNothing) {
  pb::Envelope take = sample(0, 0, 0, false);
  take.mutable_master_input()->set_take_over(true);
  send(take);
  ASSERT_TRUE(wait_event("take_over"));
  struct Case {
    pb::Envelope e;
    std::string why;
  };
  std::vector<Case> cases;
  cases.push_back({sample(1.5, 0, 0, true), "vx 1.5 is not a deflection in [-1, 1]"});
  cases.push_back({sample(0, std::nan(""), 0, true), "vy nan is not a deflection"});
  cases.push_back({sample(0, 0, -INFINITY, true), "vz -inf is not a deflection"});
  cases.push_back({sample(1, 0, 0, true, "wrist"), "device 'wrist' is not stage or arm"});
  pb::Envelope zero = sample(1, 0, 0, true);
  zero.mutable_master_input()->set_scale_um_s(0);
  cases.push_back({zero, "scale_um_s 0 is not in (0, 1000]"});
  pb::Envelope fast = sample(1, 0, 0, true);
  fast.mutable_master_input()->set_scale_um_s(5000);
  cases.push_back({fast, "scale_um_s 5000 is not in (0, 1000]"});
  for (const Case& c : cases) {
    const pb::Reply r = refused(c.e);
    EXPECT_EQ(r.code(), pb::BAD_ARGUMENT) << c.why;
    EXPECT_NE(r.reason().find(c.why), std::string::npos) << r.reason();
  }
  std::this_thread::sleep_for(300ms);
  const pb::Reply p = settled();
  EXPECT_EQ(p.position().x_um(), 0);
  EXPECT_EQ(p.position().y_um(), 0);
  EXPECT_EQ(node_log().find("executing"), std::string::npos) << node_log();
}

TEST_F(RelayedMasterTest, OnARigWithoutAManipulatorTheArmIsRefused) {
  auto j = nlohmann::json::parse(slurp(dir_ / "rig.json"));
  j["manipulator"]["driver"] = "none";
  const auto file = dir_ / "no-arm.json";
  std::ofstream(file) << j.dump(2);
  op_.reset();
  start_operator("", "", "page", file.string());
  op_client_ = operator_client();
  const pb::Reply r = refused(sample(0, 0, 1, true, "arm"));
  EXPECT_EQ(r.code(), pb::BAD_ARGUMENT);
  EXPECT_NE(r.reason().find("this rig has no manipulator"), std::string::npos) << r.reason();
}

TEST_F(RelayedMasterTest, AnOperatorNodeWithItsOwnMasterRefusesThePages) {
  op_.reset();
  start_operator("[]");
  op_client_ = operator_client();
  const pb::Reply r = refused(sample(1, 0, 0, true));
  EXPECT_EQ(r.code(), pb::REFUSED);
  EXPECT_NE(r.reason().find("start it with --master page"), std::string::npos) << r.reason();
}

}  // namespace
}  // namespace multiscope::testing
