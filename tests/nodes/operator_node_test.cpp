// The operator node as a real process with a scripted master: motion
// scaling, the dead-man rule (released button or silent device: the stage
// stops), and taking the stage over from the vision node's automatic task
// (which stops) and handing it back (the task resumes and centres the part).
#include "nodes_fixture.h"

namespace multiscope::testing {
namespace {

using OperatorNodeTest = NodesTest;

TEST_F(OperatorNodeTest, TheDeadManRuleStopsMotion) {
  start_node();
  // 2 mm/s of the stylus at 100 um/mm: 200 um/s of the stage.
  start_operator(R"([
    {"press": "take_over"},
    {"duration_s": 1.0, "velocity_mm_s": [2, 0, 0], "dead_man": true},
    {"duration_s": 1.5, "velocity_mm_s": [2, 0, 0], "dead_man": false},
    {"duration_s": 0.8, "velocity_mm_s": [0, 2, 0], "dead_man": true},
    {"duration_s": 3.0, "silent": true}
  ])");
  ASSERT_TRUE(wait_event("take_over"));
  ASSERT_TRUE(wait_event("moving"));
  const auto released = wait_event("stop");
  ASSERT_TRUE(released);
  EXPECT_NE(released->find("enabling button was released"), std::string::npos) << *released;
  auto c = client("observer");
  pb::StagePosition p = position(*c);
  for (int i = 0; i < 1000 && p.moving(); ++i) std::this_thread::sleep_for(5ms), p = position(*c);
  ASSERT_FALSE(p.moving());
  const double x_released = p.x_um();
  EXPECT_GT(x_released, 100);  // a second at 200 um/s, less the start
  EXPECT_LT(x_released, 260);
  // With the button held again the stage follows the stylus in y; then the device falls silent.
  ASSERT_TRUE(wait_event("moving"));
  const auto silent = wait_event("stop");
  ASSERT_TRUE(silent);
  EXPECT_NE(silent->find("no input from the master"), std::string::npos) << *silent;
  p = position(*c);
  for (int i = 0; i < 1000 && p.moving(); ++i) std::this_thread::sleep_for(5ms), p = position(*c);
  EXPECT_FALSE(p.moving());
  EXPECT_GT(p.y_um(), 60);
  // The stylus moved 1.5 s in x without the button: the stage did not follow.
  EXPECT_NEAR(p.x_um(), x_released, 0.5);
  ASSERT_TRUE(wait_event("script_end"));
  const pb::StagePosition end = position(*c);
  EXPECT_DOUBLE_EQ(end.x_um(), p.x_um());
  EXPECT_DOUBLE_EQ(end.y_um(), p.y_um());
  for (const auto& [id, who] : executed_moves()) EXPECT_EQ(who, "operator");
}

TEST_F(OperatorNodeTest, TakingOverStopsTheAutomaticTaskAndHandingBackResumesIt) {
  start_node();
  start_vision("1200,800,0");
  auto v = vision_client();
  pb::Envelope e = center("IC");
  e.mutable_center_target()->set_speed_um_s(300);  // slow enough to be taken over on the way
  e.mutable_center_target()->set_timeout_s(180);   // a deadline for a busy machine, resumed task included
  const auto started = v->request(e);
  ASSERT_TRUE(started && started->ok()) << (started ? started->reason() : "no reply");
  const std::string task = started->task().task_id();
  wait_stage_moved(50);
  start_operator(R"([
    {"press": "take_over"},
    {"duration_s": 0.5, "velocity_mm_s": [0, 3, 0], "dead_man": true},
    {"duration_s": 2.0, "silent": true},
    {"press": "hand_back", "resume": true}
  ])",
                 vision_commands_);
  const auto took = wait_event("take_over");
  ASSERT_TRUE(took);
  // The take-over is answered once the task has stopped the stage.
  const auto r = v->request(task_status(task));
  ASSERT_TRUE(r && r->ok());
  EXPECT_EQ(r->task().state(), pb::TASK_CANCELLED);
  EXPECT_NE(r->task().reason().find("the operator took over"), std::string::npos) << r->task().reason();
  // No new task while the operator has the stage.
  const auto refused = v->request(center("IC"));
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->code(), pb::BUSY);
  EXPECT_NE(refused->reason().find("operator"), std::string::npos) << refused->reason();
  ASSERT_TRUE(wait_event("stop"));  // the device fell silent
  // After the take-over only the operator moved the stage, until it handed back.
  const auto hand = wait_event("hand_back");
  ASSERT_TRUE(hand);
  EXPECT_NE(hand->find("resumed"), std::string::npos) << *hand;
  const auto moves = executed_moves();
  size_t first_operator = moves.size();
  for (size_t i = 0; i < moves.size(); ++i)
    if (moves[i].second == "operator") {
      first_operator = i;
      break;
    }
  ASSERT_LT(first_operator, moves.size()) << "the operator never moved the stage";
  EXPECT_GT(first_operator, 0u) << "the task had not moved the stage before the take-over";
  // The resumed task (the newest on the node) centres the part.
  const pb::TaskStatus resumed = wait_task(*v, "", 300s);
  std::cout << "[ figures  ] resumed after the hand-back: " << pb::TaskState_Name(resumed.state()) << " after "
            << resumed.frames() << " frames, " << resumed.time_s() << " s, residual " << resumed.residual_px()
            << " px\n";
  EXPECT_NE(resumed.task_id(), task);
  EXPECT_EQ(resumed.state(), pb::TASK_SUCCEEDED)
      << resumed.reason() << "\nvision log: " << vision_log() << "\nstage log: " << node_log().substr(0, 20000);
  EXPECT_LE(resumed.residual_px(), 0.5);
  // Moves between the operator's first and the hand-back are all the operator's.
  const auto after = executed_moves();
  bool handed_back = false;
  for (size_t i = first_operator; i < after.size(); ++i) {
    if (after[i].second == "vision") handed_back = true;
    if (!handed_back) {
      EXPECT_EQ(after[i].second, "operator");
    }
  }
  EXPECT_TRUE(handed_back);
}

}  // namespace
}  // namespace multiscope::testing
