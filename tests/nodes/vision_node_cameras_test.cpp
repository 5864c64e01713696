// The vision node on a rig of real cameras, as a real process beside the
// stage node: the low and middle views from image files, the high view a
// GigE Vision camera (Aravis's fake, arv-fake-gv-camera-0.8, a process on
// loopback). The camera is unplugged (killed): the node keeps publishing the
// other views with that camera's status down and why, refuses its image
// naming it, and takes it back when it is started again. Waits are for
// behaviour, with generous deadlines; the times printed are figures, not bounds.
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "camera/fake_gige_camera.h"
#include "common/http_get.h"
#include "nodes_fixture.h"

namespace multiscope::testing {
namespace {

class VisionNodeCamerasTest : public NodesTest {
 protected:
  // The rig of the fixture (keys, free ports) with real sources: 3000 frames
  // per file view (hard links of one image: the node reads them for minutes).
  void write_camera_rig() {
    cv::Mat image(480, 640, CV_8UC1);
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x) image.at<uchar>(y, x) = uchar((x + y) % 256);
    auto j = nlohmann::json::parse(slurp(dir_ / "rig.json"));
    for (const char* view : {"low", "mid"}) {
      const std::filesystem::path first = dir_ / (std::string(view) + "_0000.png");
      ASSERT_TRUE(cv::imwrite(first.string(), image));
      for (int i = 1; i < 3000; ++i) {
        char name[64];
        std::snprintf(name, sizeof name, "%s_%04d.png", view, i);
        std::filesystem::create_hard_link(first, dir_ / name);
      }
    }
    auto& cams = j.at("cameras");
    ASSERT_EQ(cams.size(), 3u);
    cams[0]["source"] = "file:" + (dir_ / "low_%04d.png").string();
    cams[1]["source"] = "file:" + (dir_ / "mid_%04d.png").string();
    cams[2]["source"] = std::string("aravis:") + kFakeGigeId +
                        "?width=640&height=480&pixel_format=Mono8&exposure_us=10000&gain=0&timeout_s=1";
    std::ofstream(dir_ / "rig.json") << j.dump(2);
  }

  void start_camera_vision() {
    vision_ = std::make_unique<NodeProcess>(
        std::vector<std::string>{"node", "vision", "--rig", (dir_ / "rig.json").string(), "--state",
                                 (dir_ / "vision").string(), "--stage", commands_, "--stage-telemetry", telemetry_,
                                 "--db", (dir_ / "parts.sqlite").string(), "--fps", "10", "--json"},
        dir_ / "vision-stderr.txt");
    ASSERT_TRUE(vision_->started());
    const auto line = vision_->read_line(120s);
    ASSERT_TRUE(line) << "the vision node printed no endpoints; stderr: " << vision_log();
    const auto j = nlohmann::json::parse(*line);
    vision_commands_ = j.at("commands").get<std::string>();
    vision_telemetry_ = j.at("telemetry").get<std::string>();
    ASSERT_EQ(j.at("cameras").get<int>(), 3);
  }

  // The next frame whose high camera is (or is not) live; frames in between
  // must have the file views live and come in order.
  std::optional<pb::VisionFrame> frame_with_high(net::Subscriber& sub, bool live, std::chrono::seconds deadline) {
    const auto until = std::chrono::steady_clock::now() + deadline;
    uint64_t last = 0;
    auto previous = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < until) {
      const auto m = sub.receive(30s);
      if (!m) {
        ADD_FAILURE() << "no vision telemetry for 30 s; log: " << vision_log();
        return std::nullopt;
      }
      const auto now = std::chrono::steady_clock::now();
      longest_gap_s_ = std::max(longest_gap_s_, std::chrono::duration<double>(now - previous).count());
      previous = now;
      const pb::VisionFrame& f = m->message.vision_frame();
      if (f.cameras_size() != 3) {
        ADD_FAILURE() << "frame " << f.frame() << " reports " << f.cameras_size() << " cameras";
        return std::nullopt;
      }
      EXPECT_GT(f.frame(), last);
      last = f.frame();
      EXPECT_TRUE(f.cameras(0).live() && f.cameras(1).live()) << "frame " << f.frame() << ": a file view is down";
      if (f.cameras(2).live() == live) return f;
    }
    return std::nullopt;
  }

  // The web node on the vision node (no stage); its port.
  int start_web() {
    // The API is what is tested, not the page: a stand-in page, so that the test needs no page build.
    std::filesystem::create_directories(dir_ / "assets");
    std::ofstream(dir_ / "assets/index.html") << "<!doctype html><title>test</title>\n";
    web_ = std::make_unique<NodeProcess>(
        std::vector<std::string>{"web", "--rig", (dir_ / "rig.json").string(), "--bind", "127.0.0.1:0", "--no-stage",
                                 "--assets", (dir_ / "assets").string(), "--vision", vision_commands_,
                                 "--vision-telemetry", vision_telemetry_, "--json"},
        dir_ / "web-stderr.txt");
    const auto line = web_->read_line(60s);
    if (!line) {
      ADD_FAILURE() << "the web node printed no address; stderr: " << slurp(dir_ / "web-stderr.txt");
      return 0;
    }
    std::smatch m;
    const std::string url = nlohmann::json::parse(*line).at("url").get<std::string>();
    EXPECT_TRUE(std::regex_search(url, m, std::regex(":(\\d+)"))) << url;
    return std::stoi(m[1]);
  }
  // A view's frame through the web node: the first answer that is not "no new frame yet" (204).
  std::pair<int, std::string> web_frame(int port, int view) {
    for (int i = 0; i < 60; ++i) {
      const HttpReply r = http_get("http://127.0.0.1:" + std::to_string(port) + "/api/views/" + std::to_string(view) +
                                   "/frame?after=0");
      if (r.status != 204) return {r.status, r.body};
    }
    return {204, ""};
  }

  // Every view's frame in one reply (a page's request), the first that is not 204.
  HttpReply web_frames(int port) {
    for (int i = 0; i < 60; ++i) {
      const HttpReply r = http_get("http://127.0.0.1:" + std::to_string(port) + "/api/frames?after=0&max_age_ms=100");
      if (r.status != 204) return r;
    }
    return {};
  }

  std::unique_ptr<NodeProcess> web_;
  double longest_gap_s_ = 0;  // between two frames' telemetry

  std::optional<pb::Reply> get_frames(net::RequestClient& c, std::vector<int> views) {
    pb::Envelope e;
    for (int v : views) e.mutable_get_frames()->add_views(v);
    e.mutable_get_frames()->set_jpeg_quality(50);
    return c.request(e);
  }
};

TEST_F(VisionNodeCamerasTest, ACameraUnpluggedIsReportedTheOthersServedAndItComesBack) {
  FakeGigeCamera fake;
  fake.start();
  write_camera_rig();
  start_node();
  start_camera_vision();
  net::SubscriberOptions so;
  so.endpoint = vision_telemetry_;
  so.topics = {"vision.frame"};
  net::Subscriber sub(context_, so);
  auto v = vision_client();

  auto f = frame_with_high(sub, true, 60s);
  ASSERT_TRUE(f) << vision_log();
  EXPECT_EQ(f->cameras(2).name(), "high");
  EXPECT_EQ(f->cameras(2).failures(), 0u);
  auto r = get_frames(*v, {});
  ASSERT_TRUE(r && r->ok()) << (r ? r->reason() : "no reply");
  ASSERT_EQ(r->images().views_size(), 3);
  for (const pb::ViewImage& im : r->images().views()) EXPECT_FALSE(im.down() || im.jpeg().empty()) << im.name();

  // Unplugged.
  fake.kill();
  const auto killed = std::chrono::steady_clock::now();
  f = frame_with_high(sub, false, 60s);
  ASSERT_TRUE(f) << "the killed camera was never reported down; log: " << vision_log();
  const double notice_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  const pb::CameraStatus high = f->cameras(2);
  EXPECT_NE(high.error().find("camera high: aravis:Aravis-Fake-GV01"), std::string::npos) << high.error();
  EXPECT_EQ(high.failures(), 1u);
  EXPECT_GT(high.frames(), 0u);
  // The other views go on while it is away, and the node answers.
  const auto g = frame_with_high(sub, true, 3s);  // none comes: frames arrive, all with the camera down
  EXPECT_FALSE(g);
  r = get_frames(*v, {2});
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok());
  EXPECT_EQ(r->code(), pb::FAILED);
  EXPECT_NE(r->reason().find("camera high"), std::string::npos) << r->reason();
  r = get_frames(*v, {});
  ASSERT_TRUE(r && r->ok()) << (r ? r->reason() : "no reply");
  ASSERT_EQ(r->images().views_size(), 3);
  EXPECT_FALSE(r->images().views(0).jpeg().empty());
  EXPECT_TRUE(r->images().views(2).down());
  EXPECT_TRUE(r->images().views(2).jpeg().empty());
  EXPECT_NE(r->images().views(2).error().find("camera high"), std::string::npos);
  pb::Envelope list;
  list.mutable_list_targets();
  r = v->request(list);
  EXPECT_TRUE(r && r->ok());
  EXPECT_NE(vision_log().find("camera high: aravis:Aravis-Fake-GV01"), std::string::npos) << vision_log();
  // The web node shows the view as down, with the reason; the others still have pictures.
  const int port = start_web();
  ASSERT_GT(port, 0);
  const auto [code, body] = web_frame(port, 2);
  EXPECT_EQ(code, 503) << body;
  EXPECT_NE(body.find("camera high"), std::string::npos) << body;
  EXPECT_EQ(web_frame(port, 0).first, 200);
  // A page's one request for all views: the two live views' JPEGs back to
  // back, the unplugged one named down with its reason and no bytes.
  const HttpReply set = web_frames(port);
  ASSERT_EQ(set.status, 200) << set.body;
  const auto meta = nlohmann::json::parse(set.header("X-Multiscope-Frames"), nullptr, false);
  ASSERT_TRUE(meta.is_object() && meta["views"].size() == 3) << set.headers;
  EXPECT_GE(meta["held_ms"].get<double>(), 0);
  std::size_t offset = 0;
  for (int view : {0, 1}) {
    const std::size_t bytes = meta["views"][view]["bytes"];
    const std::vector<uchar> jpeg(set.body.begin() + long(offset), set.body.begin() + long(offset + bytes));
    EXPECT_FALSE(cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE).empty()) << "view " << view << ": not a JPEG";
    offset += bytes;
  }
  EXPECT_EQ(offset, set.body.size());
  EXPECT_TRUE(meta["views"][2].value("down", false)) << meta.dump();
  EXPECT_EQ(meta["views"][2]["bytes"], 0);
  EXPECT_NE(meta["views"][2].value("error", "").find("camera high"), std::string::npos) << meta.dump();

  // Plugged in again.
  fake.start();
  const auto started = std::chrono::steady_clock::now();
  f = frame_with_high(sub, true, 90s);
  ASSERT_TRUE(f) << "the camera never came back; log: " << vision_log();
  const double back_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(f->cameras(2).reconnects(), 1u);
  EXPECT_EQ(f->cameras(2).failures(), 1u);
  EXPECT_TRUE(f->cameras(2).error().empty());
  r = get_frames(*v, {2});
  ASSERT_TRUE(r && r->ok()) << (r ? r->reason() : "no reply");
  ASSERT_EQ(r->images().views_size(), 1);
  EXPECT_FALSE(r->images().views(0).down());
  const std::string& bytes = r->images().views(0).jpeg();
  const std::vector<uchar> buf(bytes.begin(), bytes.end());
  const cv::Mat jpeg = cv::imdecode(buf, cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(jpeg.size(), cv::Size(640, 480));
  EXPECT_NE(vision_log().find("camera high: back (reconnect 1)"), std::string::npos) << vision_log();
  std::cout << "[ figures  ] camera killed -> reported down after " << notice_s << " s; started again (answering "
            << "discovery) -> live after " << back_s << " s; longest gap between frames " << longest_gap_s_ << " s\n";
}

}  // namespace
}  // namespace multiscope::testing
