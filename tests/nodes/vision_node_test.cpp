// The vision node as a real process beside the stage node on loopback:
// telemetry of every target in every view, frames as JPEG, pipelines set over
// the network, the selective field of view through `task center`, a stage
// node restarted mid-task, and the watchdog when the vision node hangs.
#include <signal.h>

#include <opencv2/imgcodecs.hpp>

#include "nodes_fixture.h"

namespace multiscope::testing {
namespace {

using VisionNodeTest = NodesTest;

TEST_F(VisionNodeTest, TaskCenterCentresThePartOverTheNetwork) {
  start_node();
  start_vision();
  const CliResult r = run_cli(
      {"task", "center", "--part", "IC", "--rig", (dir_ / "rig.json").string(), "--vision", vision_commands_, "--json"},
      dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err << "\nvision log: " << vision_log();
  const auto j = nlohmann::json::parse(r.out);
  std::cout << "[ figures  ] task center over the network: " << j.dump() << "\n";
  EXPECT_TRUE(j.at("succeeded").get<bool>());
  EXPECT_LE(j.at("residual_px").get<double>(), 0.5);
  EXPECT_GT(j.at("time_s").get<double>(), 0);
  EXPECT_TRUE(j.contains("residual_um"));
  // The stage sits under the part: the part at (900, 600) is centred with the stage at (-900, -600).
  auto c = client();
  const pb::StagePosition p = position(*c);
  EXPECT_NEAR(p.x_um(), -900, 5);
  EXPECT_NEAR(p.y_um(), -600, 5);
  // Every move came from the vision node.
  const auto moves = executed_moves();
  ASSERT_FALSE(moves.empty());
  for (const auto& [id, who] : moves) EXPECT_EQ(who, "vision");
}

TEST_F(VisionNodeTest, TaskCenterFailsWithTheReasonForAnUnknownPart) {
  start_node();
  start_vision();
  const CliResult r = run_cli({"task", "center", "--part", "no-such-part", "--rig", (dir_ / "rig.json").string(),
                               "--vision", vision_commands_, "--json"},
                              dir_);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("no-such-part"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("UNKNOWN_PART"), std::string::npos) << r.err;
}

TEST_F(VisionNodeTest, PublishesEveryTargetInEveryViewWithTheStagePositionAndServesFrames) {
  start_node();
  start_vision();
  net::SubscriberOptions so;
  so.endpoint = vision_telemetry_;
  so.topics = {"vision.frame"};
  net::Subscriber sub(context_, so);
  auto v = vision_client();
  pb::Envelope add;
  add.mutable_add_target()->set_part("IC");
  const auto added = v->request(add);
  ASSERT_TRUE(added && added->ok()) << (added ? added->reason() : "no reply");
  const int id = added->targets().added_id();
  // A frame where the IC is tracked: in the low and middle zoom at least (it lies outside the high zoom).
  std::optional<pb::VisionFrame> seen;
  for (int i = 0; i < 600 && !seen; ++i) {
    const auto m = sub.receive(10s);
    ASSERT_TRUE(m) << "no vision telemetry; log: " << vision_log();
    const pb::VisionFrame& f = m->message.vision_frame();
    ASSERT_EQ(f.view_names_size(), 3);
    if (f.stage_known() && f.targets_size() == 1 && f.targets(0).tracked()) seen = f;
  }
  ASSERT_TRUE(seen);
  const pb::TargetState& t = seen->targets(0);
  EXPECT_EQ(t.id(), id);
  EXPECT_EQ(t.name(), "IC");
  ASSERT_EQ(t.views_size(), 3);
  EXPECT_TRUE(t.views(0).found());
  // The world position is the plate position seen through the stage (at the origin here).
  EXPECT_NEAR(t.x_um(), 900, 5);
  EXPECT_NEAR(t.y_um(), 600, 5);
  EXPECT_NEAR(t.angle_deg(), 5, 1);
  EXPECT_DOUBLE_EQ(seen->stage().x_um(), 0);

  pb::Envelope list;
  list.mutable_list_targets();
  const auto listed = v->request(list);
  ASSERT_TRUE(listed && listed->ok());
  ASSERT_EQ(listed->targets().targets_size(), 1);
  EXPECT_EQ(listed->targets().targets(0).name(), "IC");

  // Frames: polled, every view a 640x480 JPEG; asking again with the frame number waits for a newer one.
  pb::Envelope get;
  get.mutable_get_frames()->set_jpeg_quality(85);
  const auto frames = v->request(get);
  ASSERT_TRUE(frames && frames->ok()) << (frames ? frames->reason() : "no reply");
  ASSERT_EQ(frames->images().views_size(), 3);
  for (const auto& view : frames->images().views()) {
    const std::vector<uchar> bytes(view.jpeg().begin(), view.jpeg().end());
    const cv::Mat img = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, 640);
    EXPECT_EQ(img.rows, 480);
  }
  get.mutable_get_frames()->set_after_frame(frames->images().frame() + 1000000);
  const auto none_newer = v->request(get);
  ASSERT_TRUE(none_newer && none_newer->ok());
  EXPECT_EQ(none_newer->images().views_size(), 0);

  pb::Envelope remove;
  remove.mutable_remove_target()->set_target_id(id);
  const auto removed = v->request(remove);
  ASSERT_TRUE(removed && removed->ok());
  EXPECT_EQ(removed->targets().targets_size(), 0);
  remove.clear_command_id();
  const auto again = v->request(remove);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->code(), pb::UNKNOWN_TARGET);
}

TEST_F(VisionNodeTest, StreamsFramesToSubscribersWhileTheLeaseRuns) {
  start_node();
  start_vision();
  net::SubscriberOptions so;
  so.endpoint = vision_telemetry_;
  so.topics = {"vision.images"};
  net::Subscriber sub(context_, so);
  std::this_thread::sleep_for(300ms);  // the subscription reaches the publisher
  auto v = vision_client();
  pb::Envelope s;
  s.mutable_stream_frames()->set_enable(true);
  s.mutable_stream_frames()->add_views(2);
  s.mutable_stream_frames()->set_max_fps(5);
  ASSERT_TRUE(v->request(s)->ok());
  const auto m = sub.receive(30s);
  ASSERT_TRUE(m) << "no streamed frames";
  ASSERT_EQ(m->message.frame_images().views_size(), 1);
  EXPECT_EQ(m->message.frame_images().views(0).view(), 2);
  s.mutable_stream_frames()->add_views(5);
  s.clear_command_id();
  const auto bad = v->request(s);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->code(), pb::BAD_ARGUMENT);
  EXPECT_NE(bad->reason().find("views"), std::string::npos) << bad->reason();
}

TEST_F(VisionNodeTest, ABadPipelineGetsAnErrorNamingTheArgumentAndTheNodeServesOn) {
  start_node();
  start_vision();
  auto v = vision_client();
  pb::Envelope e;
  e.mutable_set_pipeline()->set_camera(1);
  e.mutable_set_pipeline()->set_pipeline("levels:black=dark,white=150");
  auto r = v->request(e);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok());
  EXPECT_EQ(r->code(), pb::BAD_ARGUMENT);
  EXPECT_NE(r->reason().find("black"), std::string::npos) << r->reason();
  e.clear_command_id();
  e.mutable_set_pipeline()->set_camera(7);
  e.mutable_set_pipeline()->set_pipeline("open:3");
  r = v->request(e);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code(), pb::BAD_ARGUMENT);
  EXPECT_NE(r->reason().find("camera 7"), std::string::npos) << r->reason();
  // A good one is taken, and frames keep coming.
  e.clear_command_id();
  e.mutable_set_pipeline()->set_camera(1);
  e.mutable_set_pipeline()->set_pipeline("levels:black=20,white=200");
  r = v->request(e);
  ASSERT_TRUE(r && r->ok()) << (r ? r->reason() : "no reply");
  net::SubscriberOptions so;
  so.endpoint = vision_telemetry_;
  so.topics = {"vision.frame"};
  net::Subscriber sub(context_, so);
  EXPECT_TRUE(sub.receive(30s)) << "the vision node stopped publishing";
  EXPECT_NE(vision_log().find("levels:black=20,white=200"), std::string::npos) << vision_log();
}

TEST_F(VisionNodeTest, TheStageNodeKilledAndRestartedMidTaskRecoversWithoutADoubledMove) {
  start_node();
  write_rig(commands_, telemetry_);  // the restarted stage node comes back on the same ports
  open_vision_ports();
  start_vision();
  auto v = vision_client();
  const auto started = v->request(center("IC"));
  ASSERT_TRUE(started && started->ok()) << (started ? started->reason() : "no reply");
  wait_stage_moved(150);
  node_->signal(SIGKILL);
  ASSERT_TRUE(node_->wait_exit(10s));
  const size_t moves_before_restart = executed_moves().size();
  ASSERT_GT(moves_before_restart, 0u);
  start_node();
  const pb::TaskStatus s = wait_task(*v, started->task().task_id());
  std::cout << "[ figures  ] after a stage node restart: " << pb::TaskState_Name(s.state()) << " " << s.reason()
            << ", residual " << s.residual_px() << " px after " << s.frames() << " frames\n";
  EXPECT_EQ(s.state(), pb::TASK_SUCCEEDED) << s.reason() << "\nvision log: " << vision_log();
  EXPECT_LE(s.residual_px(), 0.5);
  auto c = client();
  const pb::StagePosition p = position(*c);
  EXPECT_NEAR(p.x_um(), -900, 5);
  EXPECT_NEAR(p.y_um(), -600, 5);
  // Both runs of the stage node executed moves, and no command id twice.
  const auto moves = executed_moves();
  std::set<std::string> ids;
  for (const auto& [id, who] : moves) EXPECT_TRUE(ids.insert(id).second) << "move " << id << " executed twice";
  EXPECT_GT(moves.size(), moves_before_restart) << "the restarted stage node executed no move";
}

TEST_F(VisionNodeTest, TheWatchdogStopsAMoveWhenTheVisionNodeGoesSilent) {
  start_node();
  start_vision("1200,800,0");  // at 300 um/s the move lasts seconds
  net::SubscriberOptions so;
  so.endpoint = telemetry_;
  so.topics = {"stage.watchdog"};
  net::Subscriber sub(context_, so);
  auto v = vision_client();
  pb::Envelope e = center("IC");
  e.mutable_center_target()->set_speed_um_s(300);
  const auto started = v->request(e);
  ASSERT_TRUE(started && started->ok()) << (started ? started->reason() : "no reply");
  wait_stage_moved(50);
  vision_->signal(SIGSTOP);  // the vision node hangs, its heartbeats (move-status polls) with it
  const auto m = sub.receive(30s);
  vision_->signal(SIGCONT);
  ASSERT_TRUE(m) << "no watchdog stop; stage log: " << node_log();
  EXPECT_EQ(m->message.watchdog_stop().client(), "vision");
  EXPECT_GT(m->message.watchdog_stop().silent_ms(), 200);
  EXPECT_NE(node_log().find("watchdog: no command or heartbeat from client 'vision'"), std::string::npos) << node_log();
}

}  // namespace
}  // namespace multiscope::testing
