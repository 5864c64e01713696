// Autofocus through the nodes: `task focus` asks the vision node (a real
// process, on the realistic rig's simulator, whose high zoom has a 250 um
// depth of field) to bring the IC's top into focus on the stage node's z;
// each frame's telemetry carries the views' sharpness; bad input and a
// target that cannot be focused through the binary.
#include "nodes_fixture.h"

namespace multiscope::testing {
namespace {

class VisionFocusTest : public NodesTest {
 protected:
  void SetUp() override {
    NodesTest::SetUp();
    write_rig("tcp://127.0.0.1:*", "tcp://127.0.0.1:*", "realistic");
    open_vision_ports();
  }
  CliResult task(const std::string& what, const std::string& part) {
    return run_cli(
        {"task", what, "--part", part, "--rig", (dir_ / "rig.json").string(), "--vision", vision_commands_, "--json"},
        dir_);
  }
};

TEST_F(VisionFocusTest, TaskFocusBringsTheTopOfTheCentredPartIntoFocus) {
  start_node();
  start_vision();
  const CliResult c = task("center", "IC");
  ASSERT_EQ(c.code, 0) << c.out << c.err << "\nvision log: " << vision_log();
  const CliResult r = task("focus", "IC");
  ASSERT_EQ(r.code, 0) << r.out << r.err << "\nvision log: " << vision_log();
  const auto j = nlohmann::json::parse(r.out);
  std::cout << "[ figures  ] task focus over the network: " << j.dump() << "\n";
  EXPECT_TRUE(j.at("succeeded").get<bool>());
  ASSERT_TRUE(j.at("error_um").is_number()) << "the simulator knows the truth";
  EXPECT_LE(std::abs(j.at("error_um").get<double>()), 5.0);
  EXPECT_LE(j.at("frames").get<int>(), 20);
  EXPECT_GT(j.at("time_s").get<double>(), 0);
  // The stage's z is where the task says, and the IC's top is 300 um above the plate.
  auto s = client();
  const pb::StagePosition p = position(*s);
  EXPECT_NEAR(p.z_um(), j.at("z_um").get<double>(), 0.5);
  EXPECT_NEAR(p.z_um(), 300, 5);
}

TEST_F(VisionFocusTest, FramesCarryEachViewsAndTheTargetsSharpness) {
  start_node();
  start_vision();
  auto v = vision_client();
  pb::Envelope add;
  add.mutable_add_target()->set_part("IC");
  ASSERT_TRUE(v->request(add)->ok());
  net::SubscriberOptions so;
  so.endpoint = vision_telemetry_;
  so.topics = {"vision.frame"};
  net::Subscriber sub(context_, so);
  const auto until = std::chrono::steady_clock::now() + 60s;
  bool target_seen = false;
  while (std::chrono::steady_clock::now() < until && !target_seen) {
    const auto m = sub.receive(1000ms);
    if (!m || !m->message.has_vision_frame()) continue;
    const pb::VisionFrame& f = m->message.vision_frame();
    ASSERT_EQ(f.sharpness_size(), 3);
    for (double s : f.sharpness()) EXPECT_GT(s, 0);
    for (const pb::TargetState& t : f.targets())
      for (const pb::ViewObservation& o : t.views())
        if (t.tracked() && o.found() && o.sharpness() > 0) target_seen = true;
  }
  EXPECT_TRUE(target_seen) << "no tracked target with a sharpness; vision log: " << vision_log();
}

TEST_F(VisionFocusTest, TaskFocusBadInputExitsTwoWithOneLine) {
  start_node();
  start_vision();
  const CliResult r = task("focus", "no-such-part");
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("no-such-part"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// The paper rig's simulator has an unlimited depth of field: no peak to find.
TEST_F(VisionFocusTest, TaskFocusOnOpticsWithoutAFocusPeakIsAFailure) {
  write_rig("tcp://127.0.0.1:*", "tcp://127.0.0.1:*", "paper");
  open_vision_ports();
  start_node();
  start_vision();
  ASSERT_EQ(task("center", "IC").code, 0) << vision_log();
  const CliResult r = task("focus", "IC");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("no focus peak"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j.at("succeeded").get<bool>());
}

TEST_F(VisionFocusTest, TaskFocusWithoutAVisionNodeIsAFailure) {
  start_node();
  const CliResult r = run_cli({"task", "focus", "--part", "IC", "--rig", (dir_ / "rig.json").string(), "--vision",
                               "tcp://127.0.0.1:1", "--json"},
                              dir_);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace
}  // namespace multiscope::testing
