// RemoteStage against the stage node process, and the selective field of view
// (control::center_target) running over the network through it.
#include "multiscope/nodes/remote_stage.h"

#include <iostream>

#include "multiscope/common/error.h"
#include "multiscope/control/selective_fov.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/track/teach.h"
#include "stage_node_fixture.h"

namespace multiscope::testing {
namespace {

using RemoteStageTest = StageNodeTest;

template <class T>
T get_within(std::future<T>& f, std::chrono::seconds s) {
  EXPECT_EQ(f.wait_for(s), std::future_status::ready);
  return f.get();
}

TEST_F(RemoteStageTest, MovesStopsAndRefusalsComeBackAsTheStageInterfaceSaysThem) {
  start_node();
  nodes::RemoteStage rs(client_options("remote", client_keys_), rig::rig_preset("paper").stage);
  auto f = rs.move_by(300, 200);
  stage::MoveResult r = get_within(f, 30s);
  EXPECT_EQ(r.status, stage::MoveStatus::done) << r.reason;
  EXPECT_NEAR(r.position.x_um, 300, 0.01);
  EXPECT_NEAR(rs.position().y_um, 200, 0.01);
  EXPECT_FALSE(rs.moving());

  stage::MoveRequest outside;
  outside.target = {300, 2600, 0};
  f = rs.move_to(outside);
  r = get_within(f, 30s);
  EXPECT_EQ(r.status, stage::MoveStatus::refused);
  EXPECT_NE(r.reason.find("outside the travel"), std::string::npos) << r.reason;
  EXPECT_THROW(rs.set_velocity(5000), InputError);
  rs.set_velocity(400);
  EXPECT_DOUBLE_EQ(rs.velocity(), 400);

  stage::MoveRequest far;
  far.target = {-2000, 200, 0};
  f = rs.move_to(far);
  while (rs.position().x_um > 200) std::this_thread::sleep_for(5ms);  // under way
  rs.stop("enough");
  r = get_within(f, 30s);
  EXPECT_EQ(r.status, stage::MoveStatus::stopped);
  EXPECT_NE(r.reason.find("enough"), std::string::npos) << r.reason;
  EXPECT_GT(rs.position().x_um, -2000);
}

TEST_F(RemoteStageTest, TheSelectiveFieldOfViewCentresThePartThroughTheStageNode) {
  start_node();
  const sim::MicroscopeSimulator sim(sim::optics_preset("paper"), sim::default_scene(5));
  const sim::PlacedPart& p0 = sim.scene().parts[0];
  const track::TargetModel model = track::teach_target(
      "IC", sim.render({0, 0}, 0), sim.true_views(),
      cv::RotatedRect(cv::Point2f(0, 0), cv::Size2f(float(p0.spec.length_um), float(p0.spec.width_um)),
                      float(-p0.angle_deg)),
      {p0.spec.length_um, p0.spec.width_um});
  sim::PlacedPart p = p0;
  p.x_um = 900, p.y_um = 600, p.angle_deg = 5;
  const sim::MicroscopeSimulator scene = sim.with_objects({p}, std::nullopt);

  nodes::RemoteStage rs(client_options("vision", client_keys_), rig::rig_preset("paper").stage);
  control::ServoIO io;
  io.stage = &rs;
  uint64_t frame = 0;
  io.capture = [&] {
    const stage::StagePosition s = rs.position();
    return scene.render({s.x_um, s.y_um}, ++frame);
  };
  io.wait = [](double dt_s) { std::this_thread::sleep_for(std::chrono::duration<double>(dt_s)); };
  track::MultiViewTracker tracker(scene.true_views());
  const int id = tracker.add_target(model);
  const control::ServoResult r = control::center_target(tracker, id, 2, io);
  std::cout << "[ figures  ] over the network: " << (r.succeeded ? "centred" : r.reason) << " after " << r.frames
            << " frames, residual " << r.residual_px << " px / " << r.residual_um << " um\n";
  EXPECT_TRUE(r.succeeded) << r.reason;
  EXPECT_LE(r.residual_px, 0.5);
  // The stage sits where the part is centred: under the part, within a few um.
  const stage::StagePosition at = rs.position();
  EXPECT_NEAR(at.x_um, -900, 5);
  EXPECT_NEAR(at.y_um, -600, 5);
}

}  // namespace
}  // namespace multiscope::testing
