// The gripper's path measured in the simulator's three views: its two jaws
// taught and tracked as targets of their own, fused into the tip, direction
// and opening, against the truth, while the gripper travels, turns and closes.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "experiments/world.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/sim/sim_camera.h"
#include "multiscope/track/gripper_path.h"

namespace multiscope::experiments {
namespace {

struct PathErrors {
  double tip_um = 0, opening_um = 0, angle_deg = 0, predicted_um = 0;
  int frames_tracked = 0;
};

PathErrors follow_gripper(const std::string& rig_name) {
  RigSetup setup;
  setup.rig = rig_name;
  const ExperimentRig rig = make_rig(setup);
  sim::Gripper g;
  g.x_um = 300, g.y_um = -200, g.angle_deg = 20, g.opening_um = 800;
  const std::vector<track::TargetModel> jaws = teach_jaws(rig, g);
  track::MultiViewTracker tracker(rig.views);
  for (int k = 0; k < 2; ++k) {
    const double side = k == 0 ? 1 : -1;
    const cv::Point2d corner = cv::Point2d(g.x_um, g.y_um) + track::jaw_normal(g.angle_deg) * (side * g.opening_um / 2);
    tracker.add_target(jaws[size_t(k)], corner, g.angle_deg);
  }
  // 30 frames a second: 450 um/s along x, 150 um/s along y, 6 deg/s, closing at 240 um/s.
  auto gripper_at = [&](double t) {
    sim::Gripper m = g;
    m.x_um += 450 * t, m.y_um += 150 * t, m.angle_deg += 6 * t, m.opening_um -= 240 * t;
    return m;
  };
  sim::Gripper now = g;
  camera::CameraSet cameras = rig::open_rig_cameras(
      rig.rig,
      sim::camera_sources([&] { return simulator_with(rig, {}, now); }, [] { return stage::StagePosition{}; }));
  track::GripperPathEstimator path;
  PathErrors err;
  for (int i = 0; i < 45; ++i) {
    const double t = i / 30.0;
    now = gripper_at(t);
    const track::TrackFrame f = tracker.update(capture_views(cameras), t);
    const track::GripperEstimate e = path.update(t, f.targets[0], f.targets[1], now.z_um);
    if (e.jaws_seen < 2) continue;
    ++err.frames_tracked;
    err.tip_um = std::max(err.tip_um, cv::norm(e.tip_um - cv::Point2d(now.x_um, now.y_um)));
    err.opening_um = std::max(err.opening_um, std::abs(e.opening_um - now.opening_um));
    err.angle_deg = std::max(err.angle_deg, std::abs(e.angle_deg - now.angle_deg));
    if (i >= 10) {  // once the filters have the motion: half a frame ahead
      const sim::Gripper mid = gripper_at(t + 0.5 / 30);
      err.predicted_um =
          std::max(err.predicted_um, cv::norm(path.predict(t + 0.5 / 30).tip_um - cv::Point2d(mid.x_um, mid.y_um)));
    }
  }
  std::cout << "[ figures  ] gripper path " << rig_name << ": " << err.frames_tracked << "/45 frames, tip max "
            << err.tip_um << " um, opening max " << err.opening_um << " um, angle max " << err.angle_deg
            << " deg, half a frame ahead max " << err.predicted_um << " um\n";
  return err;
}

// What the assembly needs of it: the tip inside the placement goal (5 um);
// the direction inside its 0.5 deg (the jaws square a part they close on
// within 8 deg, and the placed angle is measured on the part, not on the
// gripper); the opening to tell a grip from a miss and to keep the jaws
// clear of a part, where the margins are 100 um.
void check_path(const std::string& rig_name) {
  const PathErrors e = follow_gripper(rig_name);
  EXPECT_EQ(e.frames_tracked, 45);
  EXPECT_LT(e.tip_um, 3.0);
  EXPECT_LT(e.opening_um, 10.0);
  EXPECT_LT(e.angle_deg, 0.5);
  EXPECT_LT(e.predicted_um, 5.0);
}

TEST(GripperPathSim, FollowsTheJawsOnThePaperRig) { check_path("paper"); }
TEST(GripperPathSim, FollowsTheJawsOnTheRealisticRig) { check_path("realistic"); }

}  // namespace
}  // namespace multiscope::experiments
