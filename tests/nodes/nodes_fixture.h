#pragma once
// The stage node and the vision node (and an operator node) as real
// processes on loopback, on the paper rig with CURVE keys, every endpoint on
// a free port read back from the nodes' start-up lines.
#include <fstream>
#include <map>
#include <regex>
#include <set>

#include "stage_node_fixture.h"

namespace multiscope::testing {

class NodesTest : public StageNodeTest {
 protected:
  void SetUp() override {
    StageNodeTest::SetUp();
    open_vision_ports();
  }
  void TearDown() override {
    op_.reset();
    vision_.reset();
    StageNodeTest::TearDown();
  }

  // The vision and operator endpoints of the rig on free ports too.
  void open_vision_ports() {
    auto j = nlohmann::json::parse(slurp(dir_ / "rig.json"));
    for (const char* k : {"vision", "vision_telemetry", "operator"}) j["network"][k] = "tcp://127.0.0.1:*";
    std::ofstream(dir_ / "rig.json") << j.dump(2);
  }

  // The part the vision node's simulator shows: the demo IC at (900, 600) um, 5 degrees.
  void start_vision(const std::string& place = "900,600,5", const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args{"node",
                                  "vision",
                                  "--rig",
                                  (dir_ / "rig.json").string(),
                                  "--state",
                                  (dir_ / "vision").string(),
                                  "--stage",
                                  commands_,
                                  "--stage-telemetry",
                                  telemetry_,
                                  "--db",
                                  (dir_ / "parts.sqlite").string(),
                                  "--place",
                                  place,
                                  "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    vision_ = std::make_unique<NodeProcess>(args, dir_ / "vision-stderr.txt");
    ASSERT_TRUE(vision_->started());
    const auto line = vision_->read_line(120s);
    ASSERT_TRUE(line) << "the vision node printed no endpoints; stderr: " << vision_log();
    const auto j = nlohmann::json::parse(*line);
    vision_commands_ = j.at("commands").get<std::string>();
    vision_telemetry_ = j.at("telemetry").get<std::string>();
    ASSERT_EQ(j.at("cameras").get<int>(), 3);
  }

  // master "": the script; else --master MASTER (page: the relayed master, fed by operator_client()).
  void start_operator(const std::string& script_json, const std::string& vision = "", const std::string& master = "",
                      const std::string& rig_file = "") {
    std::ofstream(dir_ / "script.json") << script_json;
    op_ = std::make_unique<NodeProcess>(
        std::vector<std::string>{
            "node", "operator", "--rig", rig_file.empty() ? (dir_ / "rig.json").string() : rig_file, "--stage",
            commands_, "--vision", vision.empty() ? "none" : vision, "--master",
            master.empty() ? "script:" + (dir_ / "script.json").string() : master, "--scale", "100", "--json"},
        dir_ / "operator-stderr.txt");
    ASSERT_TRUE(op_->started());
    const auto line = op_->read_line(60s);
    ASSERT_TRUE(line) << "the operator node printed no endpoints; stderr: " << slurp(dir_ / "operator-stderr.txt");
    const auto j = nlohmann::json::parse(*line);
    ASSERT_EQ(j.at("node"), "operator");
    operator_commands_ = j.at("commands").get<std::string>();
  }

  std::unique_ptr<net::RequestClient> operator_client(const std::string& name = "web") {
    auto o = client_options(name, client_keys_);
    o.endpoint = operator_commands_;
    return std::make_unique<net::RequestClient>(context_, o);
  }

  // The operator's next event line of this name; the detail.
  std::optional<std::string> wait_event(const std::string& name, std::chrono::seconds deadline = 60s) {
    const auto until = std::chrono::steady_clock::now() + deadline;
    while (std::chrono::steady_clock::now() < until) {
      const auto line = op_->read_line(1s);
      if (!line) continue;
      const auto j = nlohmann::json::parse(*line);
      if (j.at("event") == name) return j.at("detail").get<std::string>();
    }
    return std::nullopt;
  }

  std::unique_ptr<net::RequestClient> vision_client(const std::string& name = "test") {
    auto o = client_options(name, client_keys_);
    o.endpoint = vision_commands_;
    o.timeout = 10000ms;  // a take-over waits for the task to stop
    return std::make_unique<net::RequestClient>(context_, o);
  }

  static pb::Envelope center(const std::string& part) {
    pb::Envelope e;
    e.mutable_center_target()->set_part(part);
    return e;
  }
  static pb::Envelope task_status(const std::string& id) {
    pb::Envelope e;
    e.mutable_get_task_status()->set_task_id(id);
    return e;
  }

  // Polls the task until it ends.
  pb::TaskStatus wait_task(net::RequestClient& c, const std::string& id, std::chrono::seconds deadline = 120s) {
    const auto until = std::chrono::steady_clock::now() + deadline;
    while (std::chrono::steady_clock::now() < until) {
      const auto r = c.request(task_status(id));
      if (r && r->ok() && r->task().state() != pb::TASK_RUNNING) return r->task();
      std::this_thread::sleep_for(100ms);
    }
    ADD_FAILURE() << "task " << id << " did not end; vision log: " << vision_log();
    return {};
  }

  // Waits until the stage has moved at least `um` from the origin.
  void wait_stage_moved(double um, std::chrono::seconds deadline = 60s) {
    auto c = client("observer");
    const auto until = std::chrono::steady_clock::now() + deadline;
    while (std::chrono::steady_clock::now() < until) {
      const pb::StagePosition p = position(*c);
      if (std::hypot(p.x_um(), p.y_um()) >= um) return;
      std::this_thread::sleep_for(10ms);
    }
    ADD_FAILURE() << "the stage did not move " << um << " um";
  }

  // Command ids of the moves the stage node executed, from its log ("executing move_to ID from 'CLIENT'").
  std::vector<std::pair<std::string, std::string>> executed_moves() const {
    std::vector<std::pair<std::string, std::string>> out;
    const std::string log = node_log();
    const std::regex line("executing (move_to|move_by|home) ([0-9a-f]+) from '([^']*)'");
    for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator(); ++it)
      out.emplace_back((*it)[2].str(), (*it)[3].str());
    return out;
  }

  std::string vision_log() const { return slurp(dir_ / "vision-stderr.txt"); }

  std::unique_ptr<NodeProcess> vision_, op_;
  std::string operator_commands_;
  std::string vision_commands_, vision_telemetry_;
};

}  // namespace multiscope::testing
