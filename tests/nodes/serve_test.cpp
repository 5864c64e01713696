// multiscope serve: the three nodes as child processes; task center through
// them; a clean stop on SIGTERM; a node that dies is reported.
#include <signal.h>

#include "common/http_get.h"
#include "nodes_fixture.h"

namespace multiscope::testing {
namespace {

using ServeTest = NodesTest;

class Served {
 public:
  Served(const std::filesystem::path& dir, const std::filesystem::path& rig) {
    process = std::make_unique<NodeProcess>(
        std::vector<std::string>{"serve", "--rig", rig.string(), "--state", (dir / "serve").string(), "--db",
                                 (dir / "parts.sqlite").string(), "--web-bind", "127.0.0.1:0", "--json"},
        dir / "serve-stderr.txt");
    if (const auto line = process->read_line(std::chrono::seconds(180))) endpoints = nlohmann::json::parse(*line);
  }
  std::unique_ptr<NodeProcess> process;
  nlohmann::json endpoints;
};

TEST_F(ServeTest, StartsTheThreeNodesAndTaskCenterCentresThePartThroughThem) {
  Served s(dir_, dir_ / "rig.json");
  ASSERT_TRUE(s.endpoints.is_object()) << slurp(dir_ / "serve-stderr.txt");
  for (const char* node : {"stage", "vision", "operator"}) {
    ASSERT_TRUE(s.endpoints.contains(node)) << s.endpoints.dump();
    EXPECT_EQ(s.endpoints[node].at("node"), node);
    EXPECT_EQ(s.endpoints[node].at("commands").get<std::string>().rfind("tcp://127.0.0.1:", 0), 0u);
  }
  // The operator page is served too, and knows both nodes.
  ASSERT_TRUE(s.endpoints.contains("web")) << s.endpoints.dump();
  const std::string url = s.endpoints["web"].at("url").get<std::string>();
  const HttpReply page = http_get(url + (url.back() == '/' ? "" : "/") + "api/config");
  ASSERT_EQ(page.status, 200) << url;
  const auto config = nlohmann::json::parse(page.body);
  EXPECT_TRUE(config.at("stage").get<bool>()) << page.body;
  EXPECT_TRUE(config.at("vision").get<bool>()) << page.body;
  // ... and the operator node, whose master is the page's gamepad.
  EXPECT_TRUE(config.at("operator").get<bool>()) << page.body;
  EXPECT_EQ(s.endpoints["operator"].at("master"), "the operator page's master (relayed)");
  const HttpReply op = http_get(url + (url.back() == '/' ? "" : "/") + "api/operator");
  ASSERT_EQ(op.status, 200) << op.body;
  EXPECT_FALSE(nlohmann::json::parse(op.body).at("in_control").get<bool>()) << op.body;
  const CliResult r = run_cli({"task", "center", "--part", "IC", "--rig", (dir_ / "rig.json").string(), "--vision",
                               s.endpoints["vision"].at("commands").get<std::string>(), "--json"},
                              dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err << "\nserve: " << slurp(dir_ / "serve-stderr.txt");
  const auto j = nlohmann::json::parse(r.out);
  std::cout << "[ figures  ] task center through serve: " << j.dump() << "\n";
  EXPECT_TRUE(j.at("succeeded").get<bool>());
  EXPECT_LE(j.at("residual_px").get<double>(), 0.5);
  // The part of serve's default scene is at (700, 450): the stage centres it from (-700, -450).
  commands_ = s.endpoints["stage"].at("commands").get<std::string>();
  auto c = client();
  const pb::StagePosition p = position(*c);
  EXPECT_NEAR(p.x_um(), -700, 5);
  EXPECT_NEAR(p.y_um(), -450, 5);

  s.process->signal(SIGTERM);
  const auto code = s.process->wait_exit(60s);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 0) << slurp(dir_ / "serve-stderr.txt");
  for (const char* node : {"stage", "vision", "operator", "web"})  // no child left behind
    EXPECT_NE(kill(pid_t(s.endpoints[node].at("pid").get<int>()), 0), 0) << node;
}

TEST_F(ServeTest, SaysSoWhenANodeDiesAndStopsTheOthers) {
  Served s(dir_, dir_ / "rig.json");
  ASSERT_TRUE(s.endpoints.is_object()) << slurp(dir_ / "serve-stderr.txt");
  kill(pid_t(s.endpoints["vision"].at("pid").get<int>()), SIGKILL);
  const auto code = s.process->wait_exit(60s);
  ASSERT_TRUE(code);
  EXPECT_NE(*code, 0);
  const std::string err = slurp(dir_ / "serve-stderr.txt");
  EXPECT_NE(err.find("the vision node"), std::string::npos) << err;
  EXPECT_NE(err.find("died"), std::string::npos) << err;
  for (const char* node : {"stage", "operator", "web"})
    EXPECT_NE(kill(pid_t(s.endpoints[node].at("pid").get<int>()), 0), 0) << node << " still runs";
}

}  // namespace
}  // namespace multiscope::testing
