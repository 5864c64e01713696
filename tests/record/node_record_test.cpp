// `multiscope node vision --record DIR` beside a real stage node: a target
// added, a pipeline changed and the part centred over the network, then the
// node stopped by a signal. The recording holds every camera's frames with
// the stage position, and events.jsonl the stage telemetry, the commands
// with their ids and outcomes, the pipeline change, the tracker's results
// per frame and view, and the task's status.
#include <gtest/gtest.h>

#include <set>

#include "multiscope/record/ome_tiff_reader.h"
#include "nodes/nodes_fixture.h"

namespace multiscope::testing {
namespace {

using NodeRecordTest = NodesTest;

TEST_F(NodeRecordTest, TheVisionNodeRecordsItsStreams) {
  start_node();
  const std::filesystem::path rec = dir_ / "rec";
  vision_ = std::make_unique<NodeProcess>(
      std::vector<std::string>{"node", "vision", "--rig", (dir_ / "rig.json").string(), "--state",
                               (dir_ / "vision").string(), "--stage", commands_, "--stage-telemetry", telemetry_,
                               "--db", (dir_ / "parts.sqlite").string(), "--place", "900,600,5", "--record",
                               rec.string(), "--json"},
      dir_ / "vision-stderr.txt");
  ASSERT_TRUE(vision_->started());
  const auto line = vision_->read_line(120s);
  ASSERT_TRUE(line) << "the vision node printed no endpoints; stderr: " << vision_log();
  vision_commands_ = nlohmann::json::parse(*line).at("commands").get<std::string>();

  auto v = vision_client();
  pb::Envelope pipe;
  pipe.mutable_set_pipeline()->set_camera(1);
  pipe.mutable_set_pipeline()->set_pipeline("levels:black=20,white=200");
  const auto piped = v->request(pipe);
  ASSERT_TRUE(piped && piped->ok());
  const CliResult centred = run_cli(
      {"task", "center", "--part", "IC", "--rig", (dir_ / "rig.json").string(), "--vision", vision_commands_, "--json"},
      dir_);
  ASSERT_EQ(centred.code, 0) << centred.err << "\nvision log: " << vision_log();
  std::this_thread::sleep_for(500ms);  // the finished task reaches the loop's record
  vision_->signal(SIGTERM);
  ASSERT_EQ(vision_->wait_exit(30s), 0) << vision_log();
  EXPECT_NE(vision_log().find("recorded"), std::string::npos) << vision_log();

  std::map<std::string, int> types;
  bool pipeline_change = false, task_done = false, tracked_ic = false, command_with_outcome = false;
  std::ifstream f(rec / "events.jsonl");
  for (std::string l; std::getline(f, l);) {
    const nlohmann::json e = nlohmann::json::parse(l);
    const std::string type = e.at("type");
    ++types[type];
    if (type == "command" && e.at("request").contains("set_pipeline"))
      command_with_outcome = !e.at("id").get<std::string>().empty() && e.at("reply").value("ok", false);
    if (type == "pipeline")
      pipeline_change = e.at("camera") == "mid" && e.at("pipeline") == "levels:black=20,white=200";
    if (type == "task") task_done = e.value("state", "") == "TASK_SUCCEEDED";
    if (type == "track")
      for (const auto& t : e.at("targets"))
        tracked_ic = tracked_ic || (t.at("name") == "IC" && t.at("tracked").get<bool>() && t.at("views").size() == 3);
  }
  for (const char* t : {"start", "stage", "command", "pipeline", "track", "task", "end"})
    EXPECT_GT(types[t], 0) << "no " << t << " event";
  EXPECT_TRUE(command_with_outcome);
  EXPECT_TRUE(pipeline_change);
  EXPECT_TRUE(task_done);
  EXPECT_TRUE(tracked_ic);
  for (const char* cam : {"low", "mid", "high"}) {
    record::OmeTiffReader t((rec / (std::string(cam) + ".ome.tif")).string());
    ASSERT_TRUE(t.has_ome_xml()) << cam;
    EXPECT_EQ(t.pages(), t.metadata().planes.size()) << cam;
    EXPECT_EQ(int(t.pages()), types["track"]) << cam;
    // The stage went to the part: the last frames were taken with it there.
    ASSERT_TRUE(t.metadata().planes.back().position_um) << cam;
    EXPECT_NEAR(t.metadata().planes.back().position_um->x, -900, 5) << cam;
  }
  std::cout << "[ figures  ] vision node recording: " << types["track"] << " frame sets, " << types["stage"]
            << " stage telemetry events, " << types["command"] << " commands\n";
}

}  // namespace
}  // namespace multiscope::testing
