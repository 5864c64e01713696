// The Recorder: a recording that tifffile reads as we wrote it, events.jsonl
// and rig.json beside it, whole captures dropped when the queue is full, a
// full disk that closes everything readable, and replay as a frame source.
#include "multiscope/record/recorder.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/cli_runner.h"
#include "multiscope/common/error.h"
#include "multiscope/record/ome_tiff_reader.h"
#include "multiscope/record/replay_source.h"
#include "record/record_test_util.h"

namespace multiscope::record {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::fresh_dir;
using testing::in_child;
using testing::test_frame;
using testing::test_plane;

const cv::Size kLow(64, 48), kHigh(320, 240);

RecorderOptions two_cameras(const fs::path& dir) {
  RecorderOptions o;
  o.dir = dir.string();
  o.cameras = {{"low", kLow, 2.5, 2.5}, {"high", kHigh, 1.0 / 1.2, 1.0 / 1.2 + 1e-6}};
  o.rig_json = "{\"name\": \"test rig\"}\n";
  return o;
}

// Capture i: each camera's test frame; even captures carry their own stage
// position, odd ones get the recorder's fallback; odd ones have an exposure.
std::vector<camera::Frame> capture(int i) {
  std::vector<camera::Frame> c(2);
  const OmePlane p = test_plane(i);
  for (int k = 0; k < 2; ++k) {
    c[size_t(k)].image = test_frame(i + 100 * k, k ? kHigh : kLow);
    c[size_t(k)].sequence = uint64_t(i);
    c[size_t(k)].timestamp_s = p.delta_t_s;
    if (i % 2 == 0) c[size_t(k)].stage_um = p.position_um;
    c[size_t(k)].exposure_s = p.exposure_s;
  }
  return c;
}

std::vector<json> read_events(const fs::path& file) {
  std::ifstream f(file);
  std::vector<json> out;
  for (std::string line; std::getline(f, line);) out.push_back(json::parse(line));  // throws on a broken line
  return out;
}

std::string python_with_tifffile() { return MULTISCOPE_TIFFFILE_PYTHON; }

// The test's standard reader: tifffile, from Debian's python3-tifffile.
TEST(Recorder, TifffileReadsTheRecordingAsRecorded) {
  ASSERT_FALSE(python_with_tifffile().empty())
      << "no python3 with tifffile was found at configure time: install python3-tifffile (scripts/install-deps.sh)";
  const fs::path d = fresh_dir("tifffile");
  RecorderOptions o = two_cameras(d / "rec");
  o.bigtiff_threshold_bytes = 1 << 20;  // the high camera's file turns BigTIFF part-way
  const int n = 24;
  json expected;
  {
    Recorder r(o);
    for (int i = 0; i < n; ++i) ASSERT_EQ(r.add_capture(capture(i), test_plane(i).position_um), uint64_t(i));
    const RecorderStats s = r.close();
    EXPECT_EQ(s.captures_dropped, 0u);
    ASSERT_EQ(s.cameras.size(), 2u);
    EXPECT_FALSE(s.cameras[0].bigtiff);
    EXPECT_TRUE(s.cameras[1].bigtiff);
    for (const auto& c : s.cameras) EXPECT_EQ(c.frames, uint64_t(n));
  }
  for (int k = 0; k < 2; ++k) {
    json planes = json::array();
    for (int i = 0; i < n; ++i) {
      const OmePlane p = test_plane(i);
      planes.push_back({{"t_s", p.delta_t_s},
                        {"position_um", {p.position_um->x, p.position_um->y, p.position_um->z}},
                        {"exposure_s", p.exposure_s ? json(*p.exposure_s) : json(nullptr)},
                        {"sum", uint64_t(cv::sum(test_frame(i + 100 * k, k ? kHigh : kLow))[0])}});
    }
    const RecordedCamera& c = o.cameras[size_t(k)];
    expected[c.name] = {{"size", {c.size_px.width, c.size_px.height}},
                        {"physical_size_um", {*c.um_per_px_x, *c.um_per_px_y}},
                        {"bigtiff", k == 1},
                        {"planes", planes}};
  }
  std::ofstream(d / "expected.json") << expected.dump();
  const std::string cmd = testing::shell_quote(python_with_tifffile()) + " " +
                          testing::shell_quote(MULTISCOPE_SOURCE_DIR "/tests/record/check_with_tifffile.py") + " " +
                          testing::shell_quote((d / "rec").string()) + " " +
                          testing::shell_quote((d / "expected.json").string()) + " > " +
                          testing::shell_quote((d / "out.txt").string()) + " 2>&1";
  const int status = std::system(cmd.c_str());
  const std::string out = testing::slurp(d / "out.txt");
  std::cout << out;
  EXPECT_EQ(WEXITSTATUS(status), 0) << out;
  fs::remove_all(d);
}

TEST(Recorder, WritesEventsAndTheRig) {
  const fs::path d = fresh_dir("events");
  {
    Recorder r(two_cameras(d));
    for (int i = 0; i < 3; ++i) {
      const auto plane = r.add_capture(capture(i), test_plane(i).position_um);
      r.add_event("stage", {{"um", {1.0 / 3, 2, 3}}});
      track::TrackFrame f;
      f.t_s = i / 30.0;
      track::TargetState s;
      s.name = "IC";
      s.tracked = true;
      s.um = {0.1, -0.2};
      s.views.resize(2);
      s.views[1].found = true;
      s.views[1].score = 97.25;
      s.px = {{1, 2}, {3, 4}};
      f.targets = {s};
      r.add_track(plane, f);
    }
    EXPECT_THROW(r.add_event("x", json::array()), InputError);
    r.close();
    EXPECT_THROW(r.add_event("late"), RuntimeFailure);
  }
  EXPECT_EQ(testing::slurp(d / "rig.json"), "{\"name\": \"test rig\"}\n");
  const std::vector<json> ev = read_events(d / "events.jsonl");
  ASSERT_EQ(ev.size(), 1u + 3 * 2 + 1);
  EXPECT_EQ(ev.front().at("type"), "start");
  EXPECT_EQ(ev.front().at("cameras"), json({"low", "high"}));
  EXPECT_EQ(ev.back().at("type"), "end");
  EXPECT_EQ(ev.back().at("captures"), 3);
  EXPECT_EQ(ev[1].at("type"), "stage");
  EXPECT_EQ(ev[1].at("um").at(0).get<double>(), 1.0 / 3);
  EXPECT_EQ(ev[2].at("type"), "track");
  EXPECT_EQ(ev[6].at("plane"), 2);
  EXPECT_EQ(ev[6].at("targets").at(0).at("views").at(1).at("score").get<double>(), 97.25);
  double last = -1;
  for (const json& e : ev) {
    EXPECT_GE(e.at("t_s").get<double>(), last);
    last = e.at("t_s").get<double>();
  }
  fs::remove_all(d);
}

TEST(Recorder, ACameraThatIsDownGetsABlackPageAndAMissingEvent) {
  const fs::path d = fresh_dir("missing");
  {
    Recorder r(two_cameras(d));
    EXPECT_EQ(r.add_capture(capture(0)), 0u);
    std::vector<camera::Frame> down = capture(1);
    down[1] = camera::Frame{};  // the high camera is down: no image
    EXPECT_EQ(r.add_capture(down), 1u);
    EXPECT_EQ(r.add_capture(capture(2)), 2u);
    r.close();
  }
  // Page k of every camera is still the same moment.
  OmeTiffReader low((d / "low.ome.tif").string()), high((d / "high.ome.tif").string());
  ASSERT_EQ(low.pages(), 3u);
  ASSERT_EQ(high.pages(), 3u);
  std::vector<cv::Mat> h;
  while (auto m = high.next()) h.push_back(*m);
  ASSERT_EQ(h.size(), 3u);
  EXPECT_EQ(cv::norm(h[0], test_frame(100, kHigh), cv::NORM_INF), 0);
  EXPECT_EQ(cv::countNonZero(h[1]), 0);
  EXPECT_EQ(h[1].size(), kHigh);
  EXPECT_EQ(cv::norm(h[2], test_frame(102, kHigh), cv::NORM_INF), 0);
  EXPECT_FALSE(high.metadata().planes.at(1).position_um);
  EXPECT_EQ(high.metadata().planes.at(1).delta_t_s, 0);
  int missing = 0;
  for (const json& e : read_events(d / "events.jsonl"))
    if (e.at("type") == "missing") {
      ++missing;
      EXPECT_EQ(e.at("plane"), 1);
      EXPECT_EQ(e.at("cameras"), json({"high"}));
    }
  EXPECT_EQ(missing, 1);
  fs::remove_all(d);
}

TEST(Recorder, RefusesADirectoryWithARecordingAndBadNames) {
  const fs::path d = fresh_dir("refuse");
  { Recorder r(two_cameras(d)); }
  EXPECT_THROW(Recorder{two_cameras(d)}, InputError);
  RecorderOptions o = two_cameras(d / "other");
  o.cameras[1].name = "low";
  EXPECT_THROW(Recorder{o}, InputError);
  o.cameras[1].name = "a/b";
  EXPECT_THROW(Recorder{o}, InputError);
  o = two_cameras(d / "third");
  {
    Recorder r(o);
    EXPECT_THROW(r.add_capture({capture(0)[0]}), InputError);  // one frame for two cameras
    std::vector<camera::Frame> c = capture(0);
    c[1].image = test_frame(0, kLow);
    EXPECT_THROW(r.add_capture(c), InputError);  // the wrong size for its camera
  }
  fs::remove_all(d);
}

// A queue that holds one capture: those that come while it is full are
// dropped whole, and the files hold exactly the captures that were kept.
TEST(Recorder, DropsWholeCapturesWhenTheQueueIsFull) {
  const fs::path d = fresh_dir("drop");
  RecorderOptions o = two_cameras(d);
  o.queue_bytes = 1;
  std::vector<int> kept;
  RecorderStats s;
  {
    Recorder r(o);
    const std::vector<camera::Frame> c = capture(0);
    for (int i = 0; i < 300; ++i) {
      const auto plane = r.add_capture(c);
      if (plane) {
        EXPECT_EQ(*plane, uint64_t(kept.size()));
        kept.push_back(i);
      }
    }
    s = r.close();
  }
  std::cout << "[ figures  ] queue of one capture: " << s.captures_dropped << " of " << s.captures
            << " captures dropped\n";
  EXPECT_EQ(s.captures, 300u);
  EXPECT_GT(s.captures_dropped, 0u);
  EXPECT_EQ(s.captures_dropped + kept.size(), 300u);
  for (const auto& cam : s.cameras) EXPECT_EQ(cam.frames, kept.size());
  EXPECT_EQ(OmeTiffReader((d / "low.ome.tif").string()).pages(), kept.size());
  EXPECT_EQ(OmeTiffReader((d / "high.ome.tif").string()).pages(), kept.size());
  size_t dropped_events = 0;
  for (const json& e : read_events(d / "events.jsonl"))
    if (e.at("type") == "dropped") {
      const int capture_index = e.at("capture").get<int>();
      EXPECT_EQ(std::count(kept.begin(), kept.end(), capture_index), 0);
      ++dropped_events;
    }
  EXPECT_EQ(dropped_events, s.captures_dropped);
  fs::remove_all(d);
}

// The recorder meets a file-size limit in a child process: add_capture and
// close say so as RuntimeFailures, and every file stays readable.
TEST(Recorder, AFileSizeLimitClosesEveryFileReadable) {
  const fs::path d = fresh_dir("recfsize");
  const fs::path message = d / "message.txt";
  const int code = in_child([&] {
    ::signal(SIGXFSZ, SIG_IGN);
    Recorder r(two_cameras(d / "rec"));
    const rlimit lim{700000, 700000};
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) return 10;
    std::string what;
    for (int i = 0; i < 2000 && what.empty(); ++i) {
      try {
        r.add_capture(capture(i % 50));
      } catch (const RuntimeFailure& e) {
        what = e.what();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    try {
      r.close();
      return 11;  // close must report the failure too
    } catch (const RuntimeFailure& e) {
      if (what.empty()) what = e.what();
    }
    const rlimit off{RLIM_INFINITY, RLIM_INFINITY};
    ::setrlimit(RLIMIT_FSIZE, &off);
    std::ofstream(message) << what;
    return 0;
  });
  ASSERT_EQ(code, 0);
  const std::string text = testing::slurp(message);
  std::cout << "[ figures  ] " << text << "\n";
  EXPECT_NE(text.find("high.ome.tif"), std::string::npos) << text;
  EXPECT_NE(text.find("closed and readable"), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 0);
  OmeTiffReader high((d / "rec" / "high.ome.tif").string()), low((d / "rec" / "low.ome.tif").string());
  ASSERT_TRUE(high.has_ome_xml());
  ASSERT_TRUE(low.has_ome_xml());
  EXPECT_EQ(high.pages(), high.metadata().planes.size());
  EXPECT_EQ(low.pages(), low.metadata().planes.size());
  // The capture that failed may have reached the cameras before the one that failed.
  EXPECT_LE(low.pages() - high.pages(), 1u);
  for (uint64_t i = 0; i < high.pages(); ++i)
    EXPECT_EQ(cv::norm(*high.next(), test_frame(int(i % 50) + 100, kHigh), cv::NORM_INF), 0) << "page " << i;
  const std::vector<json> ev = read_events(d / "rec" / "events.jsonl");
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.back().at("type"), "failure");
  fs::remove_all(d);
}

TEST(Replay, FramesComeBackWithTheirTimesAndStagePositions) {
  const fs::path d = fresh_dir("replay");
  const int n = 10;
  {
    Recorder r(two_cameras(d));
    for (int i = 0; i < n; ++i) r.add_capture(capture(i), test_plane(i).position_um);
    r.close();
  }
  EXPECT_EQ(recorded_cameras(d.string()), (std::vector<std::string>{"high", "low"}));
  std::unique_ptr<camera::FrameSource> src = open_replay("replay:" + d.string() + "#high");
  EXPECT_EQ(src->describe(), "replay:" + d.string() + "#high");
  EXPECT_EQ(src->info().kind, "replay");
  EXPECT_EQ(src->info().size_px, kHigh);
  for (int i = 0; i < n; ++i) {
    const std::optional<camera::Frame> f = src->read();
    ASSERT_TRUE(f);
    const OmePlane p = test_plane(i);
    EXPECT_EQ(f->sequence, uint64_t(i));
    EXPECT_EQ(f->timestamp_s, p.delta_t_s);
    EXPECT_EQ(f->stage_um, p.position_um);
    EXPECT_EQ(f->exposure_s, p.exposure_s);
    EXPECT_EQ(cv::norm(f->image, test_frame(i + 100, kHigh), cv::NORM_INF), 0);
  }
  EXPECT_FALSE(src->read());
  // At the recorded pace: ten frames 1/30 s apart take at least 9/30 s.
  src = open_replay("replay:" + d.string() + "#low@recorded");
  const auto t0 = std::chrono::steady_clock::now();
  while (src->read()) {
  }
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
            test_plane(n - 1).delta_t_s - test_plane(0).delta_t_s - 1e-3);
  // Bad URIs and recordings are input errors that name what is wrong.
  EXPECT_THROW(open_replay("replay:" + d.string()), InputError);  // two cameras, none named
  EXPECT_THROW(open_replay("replay:" + d.string() + "#mid"), InputError);
  EXPECT_THROW(open_replay("replay:" + (d / "nothing").string() + "#low"), InputError);
  EXPECT_THROW(open_replay("replay:" + d.string() + "#low@slow"), InputError);
  EXPECT_THROW(open_replay("replay:#low"), InputError);
  EXPECT_EQ(parse_replay_uri("replay:a/b#c@recorded").camera, "c");
  EXPECT_EQ(parse_replay_uri("replay:a/b#c@recorded").speed, ReplaySpeed::recorded);
  EXPECT_EQ(parse_replay_uri("replay:a@b/c").dir, "a@b/c");
  fs::remove_all(d);
}

}  // namespace
}  // namespace multiscope::record
