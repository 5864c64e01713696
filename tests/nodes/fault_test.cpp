// Faults injected into the running station (real processes on loopback):
// the vision node and the web node killed mid-task and started again, the
// link between the vision node and the stage node through a lossy proxy,
// and web clients that never read. In every case no command executes twice,
// the stage stops within the watchdog time when its commander falls silent,
// and the station recovers or says why it could not.
#include <httplib.h>
#include <signal.h>

#include "common/loopback.h"
#include "lossy_proxy.h"
#include "nodes_fixture.h"

namespace multiscope::testing {
namespace {

constexpr double kWatchdogMs = 200;
// The node looks at the watchdog every turn (1 ms) and the commander polls
// every 20 ms; on two shared cores a turn can come late by tens of ms.
constexpr double kWatchdogSlackMs = 60;

class FaultTest : public NodesTest {
 protected:
  void TearDown() override {
    web_.reset();
    NodesTest::TearDown();
  }

  void start_web() {
    std::filesystem::create_directories(dir_ / "assets");
    std::ofstream(dir_ / "assets/index.html") << "<!doctype html><title>multiscope</title>\n";
    web_ = std::make_unique<NodeProcess>(
        std::vector<std::string>{"web", "--rig", (dir_ / "rig.json").string(), "--bind", "127.0.0.1:0", "--stage",
                                 commands_, "--stage-telemetry", telemetry_, "--vision", vision_commands_,
                                 "--vision-telemetry", vision_telemetry_, "--parts", (dir_ / "parts.sqlite").string(),
                                 "--assets", (dir_ / "assets").string(), "--json"},
        dir_ / "web-stderr.txt");
    ASSERT_TRUE(web_->started());
    const auto line = web_->read_line(60s);
    ASSERT_TRUE(line) << "the web node printed no address; stderr: " << slurp(dir_ / "web-stderr.txt");
    web_port_ = nlohmann::json::parse(*line).at("port").get<int>();
  }
  httplib::Client http() const {
    httplib::Client c("127.0.0.1", web_port_);
    c.set_read_timeout(5, 0);
    c.set_connection_timeout(2, 0);
    return c;
  }

  // The next WatchdogStop, checked: it names `client` and came at the watchdog time.
  void expect_watchdog_stop(net::Subscriber& sub, const std::string& who) {
    const auto m = sub.receive(10s);
    ASSERT_TRUE(m) << "no watchdog stop after '" << who << "' fell silent; stage log: " << node_log();
    const pb::WatchdogStop& w = m->message.watchdog_stop();
    std::cout << "[ figures  ] '" << who << "' silent: the stage stopped after " << w.silent_ms() << " ms\n";
    EXPECT_EQ(w.client(), who);
    EXPECT_GE(w.silent_ms(), kWatchdogMs);
    EXPECT_LE(w.silent_ms(), kWatchdogMs + kWatchdogSlackMs);
    // Stopped: the position no longer changes.
    auto c = client("observer");
    const pb::StagePosition a = position(*c);
    std::this_thread::sleep_for(150ms);
    const pb::StagePosition b = position(*c);
    EXPECT_EQ(a.x_um(), b.x_um());
    EXPECT_EQ(a.y_um(), b.y_um());
  }

  void expect_no_move_twice() const {
    std::set<std::string> ids;
    for (const auto& [id, who] : executed_moves())
      EXPECT_TRUE(ids.insert(id).second) << "move " << id << " from '" << who << "' executed twice";
  }

  std::unique_ptr<net::Subscriber> watchdog_subscriber() {
    net::SubscriberOptions so;
    so.endpoint = telemetry_;
    so.topics = {"stage.watchdog"};
    auto s = std::make_unique<net::Subscriber>(context_, so);
    std::this_thread::sleep_for(200ms);  // subscribed before anything is published
    return s;
  }

  std::unique_ptr<NodeProcess> web_;
  int web_port_ = 0;
};

TEST_F(FaultTest, TheVisionNodeKilledMidTaskStopsTheStageAndARestartedOneCentresThePart) {
  start_node();
  start_vision("1200,800,0");
  auto watchdog = watchdog_subscriber();
  {
    auto v = vision_client();
    pb::Envelope e = center("IC");
    e.mutable_center_target()->set_speed_um_s(300);  // seconds of motion: killed in the middle of it
    const auto started = v->request(e);
    ASSERT_TRUE(started && started->ok()) << (started ? started->reason() : "no reply");
    wait_stage_moved(50);
    vision_->signal(SIGKILL);
    ASSERT_TRUE(vision_->wait_exit(10s));
  }
  expect_watchdog_stop(*watchdog, "vision");
  // A new vision node (same state folder) takes the task from where the stage is.
  start_vision("1200,800,0");
  auto v = vision_client();
  const auto again = v->request(center("IC"));
  ASSERT_TRUE(again && again->ok()) << (again ? again->reason() : "no reply");
  const pb::TaskStatus s = wait_task(*v, again->task().task_id(), 90s);
  EXPECT_EQ(s.state(), pb::TASK_SUCCEEDED) << s.reason() << "\nvision log: " << vision_log();
  auto c = client();
  const pb::StagePosition p = position(*c);
  EXPECT_NEAR(p.x_um(), -1200, 5);
  EXPECT_NEAR(p.y_um(), -800, 5);
  expect_no_move_twice();
}

TEST_F(FaultTest, TheWebNodeKilledMidMoveStopsTheStageAndKilledMidTaskLeavesTheTaskRunning) {
  start_node();
  start_vision();
  start_web();
  auto watchdog = watchdog_subscriber();
  // A move the page started: its commander (the web node) dies in the middle.
  {
    auto h = http();
    const auto r = h.Post("/api/stage/move_to", R"({"x_um": 2000, "y_um": 0})", "application/json");
    ASSERT_TRUE(r) << "no answer from the web node";
    ASSERT_EQ(r->status, 200) << r->body;
  }
  wait_stage_moved(100);
  web_->signal(SIGKILL);
  ASSERT_TRUE(web_->wait_exit(10s));
  expect_watchdog_stop(*watchdog, "web");

  // A task the page started runs on the vision node: the web node killed
  // and started again finds it and reports its end.
  start_web();
  const rig::RigConfig rig = rig::rig_preset("paper");
  auto c = client();
  const pb::StagePosition at = position(*c);
  // Where the part (900, 600) um is in the low-zoom view, the stage where it stopped.
  const cv::Point2d px = rig.cameras[0].geometry.to_px({900 + at.x_um(), 600 + at.y_um()});
  std::string task_id;
  {
    auto h = http();
    const nlohmann::json body{{"part", "IC"}, {"view", 0}, {"x_px", px.x}, {"y_px", px.y}};
    const auto r = h.Post("/api/center", body.dump(), "application/json");
    ASSERT_TRUE(r) << "no answer from the web node";
    ASSERT_EQ(r->status, 200) << r->body << "\nweb log: " << slurp(dir_ / "web-stderr.txt");
    task_id = nlohmann::json::parse(r->body).at("task_id").get<std::string>();
  }
  web_->signal(SIGKILL);
  ASSERT_TRUE(web_->wait_exit(10s));
  start_web();
  nlohmann::json task;
  const auto until = std::chrono::steady_clock::now() + 90s;
  while (std::chrono::steady_clock::now() < until) {
    auto h = http();
    const auto r = h.Get("/api/task");
    if (r && r->status == 200) {
      task = nlohmann::json::parse(r->body);
      if (task.value("task_id", "") == task_id && task.value("state", "") != "running") break;
    }
    std::this_thread::sleep_for(100ms);
  }
  std::cout << "[ figures  ] the task after the web node's restart: " << task.dump() << "\n";
  EXPECT_EQ(task.value("task_id", ""), task_id);
  EXPECT_EQ(task.value("state", ""), "succeeded") << "vision log: " << vision_log();
  expect_no_move_twice();
}

TEST_F(FaultTest, ALossyLinkToTheStageEndsTheTaskWithoutADoubledMove) {
  start_node();
  const int stage_port = std::stoi(commands_.substr(commands_.rfind(':') + 1));
  // 15 ms each way, and every connection cut every 700 ms.
  LossyProxy proxy(stage_port, 15ms, 700ms);
  const std::string direct = commands_;
  commands_ = proxy.endpoint();  // the vision node's stage commands go through the proxy
  start_vision();
  commands_ = direct;
  auto watchdog = watchdog_subscriber();
  auto v = vision_client();
  const auto started = v->request(center("IC"));
  ASSERT_TRUE(started && started->ok()) << (started ? started->reason() : "no reply");
  const pb::TaskStatus s = wait_task(*v, started->task().task_id(), 120s);
  std::cout << "[ figures  ] through the lossy link (" << proxy.cuts() << " cuts, " << proxy.connections()
            << " connections): " << pb::TaskState_Name(s.state()) << " '" << s.reason() << "', residual "
            << s.residual_px() << " px\n";
  EXPECT_GT(proxy.cuts(), 0);
  // Recovered, or a clear failure naming why.
  if (s.state() != pb::TASK_SUCCEEDED) {
    EXPECT_EQ(s.state(), pb::TASK_FAILED);
    EXPECT_FALSE(s.reason().empty());
  } else {
    EXPECT_LE(s.residual_px(), 0.5);
  }
  // Every watchdog stop the cuts caused came at the watchdog time.
  while (const auto m = watchdog->receive(0ms)) {
    std::cout << "[ figures  ] watchdog stop during the lossy run after " << m->message.watchdog_stop().silent_ms()
              << " ms\n";
    EXPECT_LE(m->message.watchdog_stop().silent_ms(), kWatchdogMs + kWatchdogSlackMs);
  }
  expect_no_move_twice();
}

// Connections that ask for frames and never read the answers (a browser tab
// that hangs): each holds one of the web node's request threads until it
// times out. A client that does read keeps its frame rate beside one hung
// browser (6 connections, Chrome's limit per host), and gets it back by
// itself when more such connections than the node has threads came at once.
TEST_F(FaultTest, WebClientsThatNeverReadDoNotStarveAClientThatDoes) {
  start_node();
  start_vision();
  start_web();
  auto frames_in = [&](std::chrono::milliseconds span) {
    auto h = http();
    std::uint64_t after = 0;
    int frames = 0;
    const auto until = std::chrono::steady_clock::now() + span;
    while (std::chrono::steady_clock::now() < until) {
      const auto r = h.Get("/api/views/2/frame?after=" + std::to_string(after));
      if (!r || r->status != 200) continue;
      after = nlohmann::json::parse(r->get_header_value("X-Multiscope-Frame")).value("seq", after + 1);
      ++frames;
    }
    return frames / std::chrono::duration<double>(span).count();
  };
  std::vector<int> stuck;
  auto never_read = [&](int connections) {
    for (int i = 0; i < connections; ++i) {
      const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
      const int small = 4096;
      ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
      const sockaddr_in a = loopback_address(web_port_);
      ASSERT_EQ(::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
      std::string requests;
      for (int k = 0; k < 50; ++k) requests += "GET /api/views/2/frame HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
      (void)::send(fd, requests.data(), requests.size(), MSG_NOSIGNAL);
      stuck.push_back(fd);
    }
  };
  frames_in(1s);  // the stream is running
  const double alone_fps = frames_in(2s);
  never_read(6);
  const double beside_one_fps = frames_in(2s);
  never_read(24);                       // more than the node's 16 request threads
  std::this_thread::sleep_for(2500ms);  // they time out (1 s idle, 250 ms a write)
  const double after_many_fps = frames_in(2s);
  for (const int fd : stuck) ::close(fd);
  std::cout << "[ figures  ] frames/s of a reading client: " << alone_fps << " alone, " << beside_one_fps
            << " beside 6 connections that never read, " << after_many_fps << " 2.5 s after 24 more came\n";
  // Starved, the client got 1 % of its rate (0.3 of 30 fps), and 29 % with
  // cpp-httplib's own 5 s timeouts; a client that waits a little longer than
  // a frame's period for its answer, as on a loaded host, gets every other
  // frame (50 %). The bound tells starvation from that.
  EXPECT_GT(alone_fps, 5);
  EXPECT_GE(beside_one_fps, 0.45 * alone_fps) << "web log: " << slurp(dir_ / "web-stderr.txt");
  EXPECT_GE(after_many_fps, 0.45 * alone_fps) << "web log: " << slurp(dir_ / "web-stderr.txt");
}

}  // namespace
}  // namespace multiscope::testing
