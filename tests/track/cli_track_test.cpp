// `multiscope track` through the binary: on footage made from real
// photographs (photo_sequence.h, written as PNG files) from a box in the
// first frame and from a part of the parts database; over a replayed
// recording with --view; --out's frames and plot; and bad input, one line
// and exit 2 each.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/cli_fixture.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/db/teach_part.h"
#include "track/photo_sequence.h"

namespace multiscope::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class TrackCli : public CliTest {
 protected:
  // The sequence's frames as dir/NAME/frame_NNN.png; its file: pattern.
  std::string write_frames(const PhotoSequence& q, const std::string& name) const {
    fs::create_directories(dir_ / name);
    for (size_t i = 0; i < q.frames.size(); ++i) {
      char f[32];
      std::snprintf(f, sizeof f, "frame_%03zu.png", i);
      EXPECT_TRUE(cv::imwrite((dir_ / name / f).string(), q.frames[i]));
    }
    return "file:" + (dir_ / name / "frame_%03d.png").string();
  }

  void expect_input_error(const std::vector<std::string>& args, const std::string& names) const {
    std::string line;
    for (const auto& a : args) line += " " + a;
    const CliResult r = run(args);
    EXPECT_EQ(r.code, 2) << line << "\nstderr: " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << line << "\nstderr: " << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << line << "\nstderr should name '" << names << "': " << r.err;
    EXPECT_TRUE(r.out.empty()) << line << "\nstdout: " << r.out;
  }
};

struct Score {
  int frames = 0, within = 0, lost = 0;
  double rms_px = 0, ms_per_frame = 0;
};

// Scores a --json run against the truth. `offset`: the model's centre from
// the part's in frame 0 (zero for --init), which turns with the part.
Score score(const json& j, const PhotoSequence& q, cv::Point2d offset = {0, 0}) {
  Score s;
  s.ms_per_frame = j.at("ms_per_frame").get<double>();
  s.lost = j.at("lost").get<int>();
  double sum2 = 0;
  for (const json& f : j.at("frames")) {
    const size_t i = f.at("index").get<size_t>();
    ++s.frames;
    if (!f.at("found").get<bool>()) continue;
    const double a = q.truth[i].z * CV_PI / 180, c = std::cos(a), sn = std::sin(a);
    const cv::Point2d want(q.truth[i].x + c * offset.x + sn * offset.y, q.truth[i].y - sn * offset.x + c * offset.y);
    const double e = std::hypot(f.at("x").get<double>() - want.x, f.at("y").get<double>() - want.y);
    const double ea = std::abs(std::remainder(f.at("angle").get<double>() - q.truth[i].z, 360.0));
    sum2 += e * e;
    s.within += (e <= 1 && ea <= 0.5) ? 1 : 0;
  }
  s.rms_px = std::sqrt(sum2 / std::max(1, s.frames - s.lost));
  return s;
}

// The targets through the binary: >= 98 % of frames within 1 px and
// 0.5 deg, RMS <= 0.15 px, no frame lost; and the JSON has exactly its keys.
TEST_F(TrackCli, TracksTheRealPhotographSequencesFromABox) {
  int sequences = 0;
  for (int k = 0; k < 3; ++k) {
    const auto q = photo_sequence(k);
    if (!q) continue;
    ++sequences;
    const std::string src = write_frames(*q, "seq" + std::to_string(k));
    const cv::Rect b = q->init_box;
    const std::string box = std::to_string(b.x) + "," + std::to_string(b.y) + "," + std::to_string(b.width) + "," +
                            std::to_string(b.height);
    const CliResult r = run({"track", "--source", src, "--init", box, "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_EQ(count_lines(r.out), 1);
    const json j = json::parse(r.out);
    EXPECT_EQ(j.size(), 3u) << "keys: frames, ms_per_frame, lost";
    ASSERT_EQ(j.at("frames").size(), q->frames.size());
    for (const json& f : j.at("frames")) {
      EXPECT_EQ(f.size(), 6u) << f.dump();
      for (const char* key : {"index", "found", "x", "y", "angle", "score"}) EXPECT_TRUE(f.contains(key)) << key;
    }
    const Score s = score(j, *q);
    std::cout << "[ figures  ] track " << q->name << ": " << s.within << "/" << s.frames
              << " frames within 1 px and 0.5 deg, RMS " << s.rms_px << " px, lost " << s.lost << ", " << s.ms_per_frame
              << " ms per frame\n";
    EXPECT_GE(s.within, int(std::ceil(0.98 * s.frames))) << q->name;
    EXPECT_LE(s.rms_px, 0.15) << q->name;
    EXPECT_EQ(s.lost, 0) << q->name;
  }
  if (sequences == 0) GTEST_SKIP() << "the photographs are absent: run `make testdata` (scripts/fetch-test-data.sh)";
}

// From a part taught into a parts database from the first frame: the whole
// first frame is searched, then the part is followed as from a box.
TEST_F(TrackCli, TracksAPartOfThePartsDatabase) {
  const auto q = photo_sequence(1);
  if (!q) GTEST_SKIP() << "the photographs are absent: run `make testdata` (scripts/fetch-test-data.sh)";
  const std::string src = write_frames(*q, "seq");
  const std::string db_file = (dir_ / "parts.sqlite").string();
  {
    db::PartsDb parts = db::PartsDb::open(db_file);
    parts.add({.name = "patch", .size_um = {128, 96}});
    const geometry::ViewGeometry cam = geometry::ViewGeometry::from_parameters("cam", 1.0, {640, 480}, 1.0, 0, {0, 0});
    const cv::Rect b = q->init_box;
    const cv::RotatedRect region({float(b.x + (b.width - 1) / 2.0), float(b.y + (b.height - 1) / 2.0)},
                                 {float(b.width), float(b.height)}, 0);
    parts.set_models("patch", db::teach_from_view("patch", {q->frames[0]}, {cam}, 0, region, {128, 96}));
  }
  const CliResult r = run({"track", "--source", src, "--part", "patch", "--db", db_file, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  // The taught model's centre is where the box's was in frame 0.
  const json& f0 = j.at("frames").at(0);
  ASSERT_TRUE(f0.at("found").get<bool>());
  const cv::Point2d offset(f0.at("x").get<double>() - q->truth[0].x, f0.at("y").get<double>() - q->truth[0].y);
  const Score s = score(j, *q, offset);
  std::cout << "[ figures  ] track --part on " << q->name << ": " << s.within << "/" << s.frames << ", RMS " << s.rms_px
            << " px (model centre offset " << offset << "), lost " << s.lost << "\n";
  EXPECT_LE(cv::norm(offset), 1.0);
  EXPECT_GE(s.within, int(std::ceil(0.98 * s.frames)));
  EXPECT_LE(s.rms_px, 0.15);
  EXPECT_EQ(s.lost, 0);
  expect_input_error({"track", "--source", src, "--part", "nothing", "--db", db_file}, "nothing");
  expect_input_error({"track", "--source", src, "--part", "patch", "--db", db_file, "--view", "mid"}, "mid");
}

TEST_F(TrackCli, OutWritesAnnotatedFramesAndAPlot) {
  const auto q = photo_sequence(0, 20);
  if (!q) GTEST_SKIP() << "the photographs are absent: run `make testdata` (scripts/fetch-test-data.sh)";
  const std::string src = write_frames(*q, "seq");
  const CliResult r = run({"track", "--source", src, "--init", "260,196,120,88", "--out", (dir_ / "out").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("20 frames, 0 lost"), std::string::npos) << r.out;
  for (const char* f : {"frame_00000.png", "frame_00019.png", "track.png", "track.json"})
    EXPECT_TRUE(fs::exists(dir_ / "out" / f)) << f;
  EXPECT_EQ(cv::imread((dir_ / "out" / "frame_00019.png").string()).size(), cv::Size(640, 480));
  EXPECT_EQ(json::parse(slurp(dir_ / "out" / "track.json")).at("frames").size(), 20u);
}

// A recording of the simulator (multiscope record), tracked in one camera
// with --view: the plate's texture in a box of the still low zoom stays put.
TEST_F(TrackCli, TracksOneCameraOfARecording) {
  const std::string rec = (dir_ / "rec").string();
  const CliResult made = run({"record", "--rig", "paper", "--out", rec, "--frames", "8", "--fps", "0", "--json"});
  ASSERT_EQ(made.code, 0) << made.err;
  const CliResult r = run({"track", "--source", "replay:" + rec, "--view", "low", "--init", "280,200,80,80", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j.at("frames").size(), 8u);
  EXPECT_EQ(j.at("lost").get<int>(), 0);
  for (const json& f : j.at("frames")) {
    EXPECT_NEAR(f.at("x").get<double>(), 319.5, 0.05) << f.dump();
    EXPECT_NEAR(f.at("y").get<double>(), 239.5, 0.05) << f.dump();
  }
  const CliResult same = run({"track", "--source", "replay:" + rec + "#low", "--init", "280,200,80,80", "--json"});
  ASSERT_EQ(same.code, 0) << same.err;
  EXPECT_EQ(json::parse(same.out).at("frames"), j.at("frames"));
  expect_input_error({"track", "--source", "replay:" + rec, "--init", "280,200,80,80"}, "name one");
  expect_input_error({"track", "--source", "replay:" + rec + "#low", "--view", "high", "--init", "1,1,9,9"}, "low");
}

TEST_F(TrackCli, BadInputIsOneLineAndExitTwo) {
  const cv::Mat texture(480, 640, CV_8UC1);
  cv::randu(texture, 0, 255);
  ASSERT_TRUE(cv::imwrite((dir_ / "one.png").string(), texture));
  ASSERT_TRUE(cv::imwrite((dir_ / "flat.png").string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(77))));
  std::ofstream(dir_ / "text.png") << "not an image";
  const std::string one = "file:" + (dir_ / "one.png").string();
  // A missing or unreadable source, an empty sequence.
  expect_input_error({"track", "--source", "file:" + (dir_ / "none.png").string(), "--init", "1,1,20,20"}, "none.png");
  expect_input_error({"track", "--source", "video:" + (dir_ / "none.avi").string(), "--init", "1,1,20,20"}, "none.avi");
  expect_input_error({"track", "--source", "file:" + (dir_ / "text.png").string(), "--init", "1,1,20,20"}, "text.png");
  expect_input_error({"track", "--source", "file:" + (dir_ / "seq_%03d.png").string(), "--init", "1,1,20,20"},
                     "seq_%03d.png");
  expect_input_error({"track", "--source", "replay:" + (dir_ / "norec").string(), "--init", "1,1,20,20"}, "norec");
  expect_input_error({"track", "--source", "camera:0", "--init", "1,1,20,20"}, "camera:0");
  // A box outside the frame, of no size, or flat.
  expect_input_error({"track", "--source", one, "--init", "600,400,100,100"}, "outside");
  expect_input_error({"track", "--source", one, "--init", "-5,10,40,40"}, "outside");
  expect_input_error({"track", "--source", one, "--init", "10,10,0,40"}, "positive");
  expect_input_error({"track", "--source", one, "--init", "10,10,40"}, "X,Y,W,H");
  expect_input_error({"track", "--source", "file:" + (dir_ / "flat.png").string(), "--init", "10,10,40,40"}, "flat");
  // Neither or both of --init and --part; bad angles and pipelines.
  expect_input_error({"track", "--source", one}, "--init");
  expect_input_error({"track", "--source", one, "--init", "10,10,40,40", "--part", "IC"}, "--init");
  expect_input_error({"track", "--source", one, "--init", "10,10,40,40", "--angles=30:10"}, "--angles");
  expect_input_error({"track", "--source", one, "--init", "10,10,40,40", "--pipeline", "nosuchstep"}, "nosuchstep");
  expect_input_error({"track", "--source", one, "--part", "IC", "--db", (dir_ / "no.sqlite").string()}, "no.sqlite");
}

}  // namespace
}  // namespace multiscope::testing
