// A simulated run is recorded while it is tracked; replaying the recording
// (rig::replay_rig, rig::open_rig_cameras: each camera through its own
// pipeline, with its recorded times and stage positions) through the same
// tracker gives the same results, bit for bit: every TargetState, and what
// events.jsonl kept of the live run.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "experiments/world.h"
#include "multiscope/record/recorder.h"
#include "multiscope/record/track_json.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/stage/simulated_stage.h"

namespace multiscope::record {
namespace {

namespace fs = std::filesystem;
namespace ex = experiments;

// Exact equality of everything the tracker says (== on doubles, on purpose).
void expect_same(const track::TrackFrame& a, const track::TrackFrame& b, int frame) {
  ASSERT_EQ(a.targets.size(), b.targets.size()) << "frame " << frame;
  EXPECT_EQ(a.t_s, b.t_s) << "frame " << frame;
  for (size_t k = 0; k < a.targets.size(); ++k) {
    const track::TargetState &s = a.targets[k], &r = b.targets[k];
    const std::string at = "frame " + std::to_string(frame) + " target " + s.name;
    EXPECT_EQ(s.name, r.name) << at;
    EXPECT_EQ(s.tracked, r.tracked) << at;
    EXPECT_EQ(s.lost_frames, r.lost_frames) << at;
    EXPECT_EQ(s.um, r.um) << at;
    EXPECT_EQ(s.velocity_um_s, r.velocity_um_s) << at;
    EXPECT_EQ(s.angle_deg, r.angle_deg) << at;
    EXPECT_EQ(s.size_um, r.size_um) << at;
    EXPECT_EQ(s.px, r.px) << at;
    ASSERT_EQ(s.views.size(), r.views.size()) << at;
    for (size_t v = 0; v < s.views.size(); ++v) {
      const track::ViewObservation &o = s.views[v], &q = r.views[v];
      EXPECT_TRUE(o.expected == q.expected && o.found == q.found && o.used == q.used && o.px == q.px &&
                  o.angle_deg == q.angle_deg && o.score == q.score)
          << at << " view " << v;
    }
  }
  ASSERT_EQ(a.distances.size(), b.distances.size());
  for (size_t i = 0; i < a.distances.size(); ++i) {
    EXPECT_EQ(a.distances[i].um, b.distances[i].um) << "frame " << frame;
    EXPECT_EQ(a.distances[i].px, b.distances[i].px) << "frame " << frame;
  }
}

TEST(ReplayTracking, ReplayGivesTheLiveResultsBitForBit) {
  ex::RigSetup setup;
  setup.rig = "realistic";  // its cameras' pipelines (levels, notch filters) run in both runs
  setup.calibrate = ex::Calibrate::no;
  ex::ExperimentRig rig = ex::make_rig(setup);
  const sim::PartSpec spec = ex::ic_part(7, {0, 0}, 0).spec;
  const track::TargetModel ic = ex::teach_part(rig, spec);
  track::TargetModel ic2 = ic;
  ic2.name = "IC-2";
  const sim::MicroscopeSimulator scene =
      ex::simulator_with(rig, {ex::ic_part(7, {-450, 300}, 35), ex::ic_part(7, {650, -350}, -20)});
  const auto tracker_for = [&](const std::vector<geometry::ViewGeometry>& views) {
    track::MultiViewTracker t(views);
    t.add_target(ic, cv::Point2d(-450, 300), 35);
    t.add_target(ic2);  // acquired from the low zoom in the first frame
    return t;
  };

  const fs::path dir = fs::temp_directory_path() / ("multiscope_replay_tracking_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const int n = 45;
  std::vector<track::TrackFrame> live;
  std::vector<std::vector<camera::Frame>> live_raw;
  {
    // The live run: the stage moves along x and back while both ICs are tracked.
    stage::SimulatedStage st(rig.rig.stage);
    camera::CameraSet cams = ex::sim_cameras(rig, scene, [&st] { return st.position(); });
    track::MultiViewTracker tracker = tracker_for(rig.views);
    Recorder rec(rig::recording_options(rig.rig, dir.string()));
    for (int i = 0; i < n; ++i) {
      camera::CameraCapture c = cams.capture();
      const std::optional<uint64_t> plane = rec.add_capture(c.raw);
      ASSERT_EQ(plane, uint64_t(i));
      live.push_back(tracker.update(c.filtered, c.raw[0].timestamp_s));
      rec.add_track(plane, live.back());
      live_raw.push_back(c.raw);
      stage::MoveRequest m;
      m.target = {300 * std::sin(i * 0.15), 40.0 * std::sin(i * 0.05), 0};
      m.speed_um_s = 900;
      st.move_to(m);
      st.advance(1.0 / 30);
    }
    const RecorderStats s = rec.close();
    ASSERT_EQ(s.captures_dropped, 0u);
  }
  int tracked = 0;
  for (const auto& f : live) tracked += (f.targets[0].tracked && f.targets[1].tracked) ? 1 : 0;
  EXPECT_GE(tracked, n - 2) << "the live run must track both parts to be a test of anything";

  // The replay: the rig as recorded, its cameras replaying their files.
  const rig::RigConfig replayed = rig::replay_rig(dir.string());
  std::vector<geometry::ViewGeometry> views;
  for (const auto& c : replayed.cameras) views.push_back(c.geometry);
  camera::CameraSet cams = rig::open_rig_cameras(replayed);
  track::MultiViewTracker tracker = tracker_for(views);
  for (int i = 0; i < n; ++i) {
    const std::optional<camera::CameraCapture> c = cams.read();
    ASSERT_TRUE(c) << "frame " << i;
    for (size_t v = 0; v < c->raw.size(); ++v) {
      EXPECT_EQ(c->raw[v].timestamp_s, live_raw[size_t(i)][v].timestamp_s);
      EXPECT_EQ(c->raw[v].stage_um, live_raw[size_t(i)][v].stage_um);
      EXPECT_EQ(cv::norm(c->raw[v].image, live_raw[size_t(i)][v].image, cv::NORM_INF), 0);
    }
    expect_same(live[size_t(i)], tracker.update(c->filtered, c->raw[0].timestamp_s), i);
  }
  EXPECT_FALSE(cams.read());

  // And the live results as events.jsonl kept them.
  std::ifstream f(dir / "events.jsonl");
  int seen = 0;
  for (std::string line; std::getline(f, line);) {
    const nlohmann::json e = nlohmann::json::parse(line);
    if (e.at("type") != "track") continue;
    const int plane = e.at("plane").get<int>();
    ASSERT_LT(plane, n);
    expect_same(live[size_t(plane)], track_frame_from_json(e, "events.jsonl"), plane);
    ++seen;
  }
  EXPECT_EQ(seen, n);
  std::cout << "[ figures  ] " << n << " frames of 3 cameras recorded and replayed; both ICs tracked in " << tracked
            << "; every TargetState identical\n";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace multiscope::record
