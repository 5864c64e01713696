// The assembly through the nodes, as real processes on the paper rig: the
// stage node with the simulated gripper's world, the vision node rendering
// it, and `multiscope task assemble` (or the test's own client) asking the
// vision node to pick the IC and place it. The truth is the stage node's
// world: where the part really lies at the end.
#include "nodes_fixture.h"

namespace multiscope::testing {
namespace {

class AssembleTaskTest : public NodesTest {
 protected:
  // The IC at (900, 600) um, 5 degrees, on both nodes.
  void start_station() {
    start_node({"--gripper", "--place", "900,600,5"});
    start_vision("900,600,5", {"--gripper"});
  }
  CliResult assemble(const std::vector<std::string>& goal) {
    std::vector<std::string> args{"task",     "assemble",      "--part", "IC", "--rig", (dir_ / "rig.json").string(),
                                  "--vision", vision_commands_};
    args.insert(args.end(), goal.begin(), goal.end());
    args.push_back("--json");
    return run_cli(args, dir_);
  }
  static pb::Envelope assemble_request(double x_um, double y_um, double angle_deg) {
    pb::Envelope e;
    pb::AssembleTarget* a = e.mutable_assemble_target();
    a->set_part("IC");
    a->set_x_um(x_um), a->set_y_um(y_um), a->set_angle_deg(angle_deg);
    return e;
  }
  // Polls the running task until its leg is `leg` (or it ended); its status then.
  pb::TaskStatus wait_leg(net::RequestClient& c, const std::string& id, const std::string& leg) {
    const auto until = std::chrono::steady_clock::now() + 120s;
    pb::TaskStatus s;
    while (std::chrono::steady_clock::now() < until) {
      const auto r = c.request(task_status(id));
      if (r && r->ok()) s = r->task();
      if (s.state() != pb::TASK_RUNNING || s.leg() == leg) return s;
      std::this_thread::sleep_for(20ms);
    }
    ADD_FAILURE() << "the task never reached the leg " << leg << "; vision log: " << vision_log();
    return s;
  }
  // The arm's state from the stage node.
  pb::ArmState arm_state() {
    auto c = client("observer");
    pb::Envelope e;
    e.mutable_get_position();
    const auto r = c->request(e);
    EXPECT_TRUE(r && r->ok());
    return r ? r->arm_state() : pb::ArmState{};
  }
};

TEST_F(AssembleTaskTest, TaskAssemblePicksThePartAndPlacesItOnASiteWithinTheGoal) {
  start_station();
  const CliResult r = assemble({"--to-site", "socket-A"});
  ASSERT_EQ(r.code, 0) << r.out << r.err << vision_log();
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j.at("succeeded").get<bool>());
  // socket-A of the presets: (-1500, 600) um, 0 degrees.
  EXPECT_EQ(j.at("goal"), nlohmann::json({-1500.0, 600.0, 0.0}));
  // The goal, by the truth: within 5 um and 0.5 degrees.
  EXPECT_LE(j.at("truth_error_um").get<double>(), 5.0) << r.out;
  EXPECT_LE(j.at("truth_angle_error_deg").get<double>(), 0.5) << r.out;
  EXPECT_LE(j.at("placement_error_um").get<double>(), 5.0) << r.out;
  std::vector<std::string> legs;
  for (const auto& l : j.at("legs")) {
    legs.push_back(l.at("name").get<std::string>());
    EXPECT_TRUE(l.at("ok").get<bool>()) << l.dump();
  }
  for (const char* leg : {"centre", "approach", "descend", "close", "lift", "travel", "lower", "release", "retract"})
    EXPECT_NE(std::find(legs.begin(), legs.end(), leg), legs.end()) << leg << " missing in " << r.out;
  // Progress, leg by leg, on stderr.
  EXPECT_NE(r.err.find("assemble IC: travel"), std::string::npos) << r.err;
  // The stage node gripped and released the part.
  EXPECT_NE(node_log().find("grasped part 0"), std::string::npos) << node_log();
}

TEST_F(AssembleTaskTest, BadGoalsAndAVisionNodeWithoutAGripperGetClearErrors) {
  start_node({"--gripper", "--place", "900,600,5"});
  start_vision("900,600,5");  // no --gripper: no jaws' models
  CliResult r = assemble({"--to", "0,0,0"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("no jaw models"), std::string::npos) << r.err;
  r = assemble({"--to-site", "socket-Z"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("site 'socket-Z'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("socket-A, socket-B"), std::string::npos) << r.err;
  r = assemble({"--to", "9000,0,0"});  // the stage's travel is 2.5 mm each way
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("cannot bring it under the high zoom"), std::string::npos) << r.err;
  r = assemble({"--to", "1,2"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("not x_um,y_um,angle_deg"), std::string::npos) << r.err;
  r = assemble({});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--to-site"), std::string::npos) << r.err;
  r = assemble({"--to", "0,0,0", "--to-site", "socket-A"});
  EXPECT_EQ(r.code, 2) << r.err;
  // Nothing moved.
  EXPECT_TRUE(executed_moves().empty()) << node_log();
}

TEST_F(AssembleTaskTest, TheOperatorTakesOverMidLegTheArmStopsAndHandingBackResumesToThePlacement) {
  start_station();
  auto vc = vision_client();
  const pb::Envelope start = assemble_request(-800, 900, 40);
  const auto started = vc->request(start);
  ASSERT_TRUE(started && started->ok()) << (started ? started->reason() : "no reply") << vision_log();
  const std::string id = started->task().task_id();
  // Mid-approach: the arm is carrying the open jaws over to the part.
  ASSERT_EQ(wait_leg(*vc, id, "approach").leg(), "approach");
  std::this_thread::sleep_for(300ms);
  pb::Envelope take;
  take.mutable_take_over()->set_reason("test");
  const auto took = vc->request(take);
  ASSERT_TRUE(took && took->ok());
  EXPECT_EQ(took->task().state(), pb::TASK_CANCELLED);
  EXPECT_NE(took->task().reason().find("the operator took over"), std::string::npos) << took->task().reason();
  EXPECT_EQ(took->task().leg(), "approach");
  // The arm is stopped and stays where it stopped.
  const pb::ArmState a0 = arm_state();
  EXPECT_FALSE(a0.moving());
  std::this_thread::sleep_for(500ms);
  const pb::ArmState a1 = arm_state();
  EXPECT_NEAR(a1.x_um(), a0.x_um(), 1e-6);
  EXPECT_NEAR(a1.y_um(), a0.y_um(), 1e-6);
  // While the operator has the station, no assembly starts.
  const auto refused = vc->request(assemble_request(-800, 900, 40));
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->code(), pb::BUSY);
  // Handed back with resume: the assembly starts again from where things are, and places the part.
  pb::Envelope back;
  back.mutable_hand_back()->set_resume(true);
  const auto resumed = vc->request(back);
  ASSERT_TRUE(resumed && resumed->ok() && resumed->has_task()) << vision_log();
  const pb::TaskStatus done = wait_task(*vc, resumed->task().task_id(), 180s);
  EXPECT_EQ(done.state(), pb::TASK_SUCCEEDED) << done.reason() << vision_log();
  ASSERT_TRUE(done.truth_known());
  EXPECT_LE(done.truth_error_um(), 5.0);
  EXPECT_LE(done.truth_angle_error_deg(), 0.5);
}

TEST_F(AssembleTaskTest, TakenOverWithThePartInTheJawsTheAssemblyIsNotResumed) {
  start_station();
  auto vc = vision_client();
  const auto started = vc->request(assemble_request(500, -400, 0));
  ASSERT_TRUE(started && started->ok()) << (started ? started->reason() : "no reply") << vision_log();
  const std::string id = started->task().task_id();
  ASSERT_EQ(wait_leg(*vc, id, "lift").leg(), "lift");
  pb::Envelope take;
  take.mutable_take_over();
  const auto took = vc->request(take);
  ASSERT_TRUE(took && took->ok());
  EXPECT_EQ(took->task().state(), pb::TASK_CANCELLED);
  EXPECT_FALSE(arm_state().moving());
  pb::Envelope back;
  back.mutable_hand_back()->set_resume(true);
  const auto r = vc->request(back);
  ASSERT_TRUE(r && r->ok());
  EXPECT_FALSE(r->has_task());
  EXPECT_NE(r->reason().find("in the jaws"), std::string::npos) << r->reason();
}

}  // namespace
}  // namespace multiscope::testing
