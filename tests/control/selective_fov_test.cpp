#include "multiscope/control/selective_fov.h"

#include <gtest/gtest.h>

#include <iostream>

#include "multiscope/common/error.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/stage/simulated_stage.h"
#include "multiscope/track/teach.h"

namespace multiscope::control {
namespace {

// One IC; its models are taught with it at the plate origin and the stage at
// rest, then the part is put elsewhere on the plate for each run.
struct ServoScene {
  sim::MicroscopeSimulator sim;
  track::TargetModel model;
  ServoScene() : sim(sim::optics_preset("paper"), sim::default_scene(5)) {
    const sim::PlacedPart& p = sim.scene().parts[0];
    model = track::teach_target(
        "IC", sim.render({0, 0}, 0), sim.true_views(),
        cv::RotatedRect(cv::Point2f(0, 0), cv::Size2f(float(p.spec.length_um), float(p.spec.width_um)),
                        float(-p.angle_deg)),
        {p.spec.length_um, p.spec.width_um});
  }
  ServoResult run(cv::Point2d part_um, double angle_deg) {
    sim::PlacedPart p = sim.scene().parts[0];
    p.x_um = part_um.x, p.y_um = part_um.y, p.angle_deg = angle_deg;
    const sim::MicroscopeSimulator scene = sim.with_objects({p}, std::nullopt);
    stage::SimulatedStage st;
    uint64_t frame = 0;
    ServoIO io;
    io.stage = &st;
    io.capture = [&] {
      const stage::StagePosition s = st.position();
      return scene.render({s.x_um, s.y_um}, ++frame);
    };
    io.wait = [&](double dt) { st.advance(dt); };
    track::MultiViewTracker tracker(scene.true_views());
    const int id = tracker.add_target(model);
    return center_target(tracker, id, 2, io);
  }
};

TEST(SelectiveFov, CentresThePartFromFarStarts) {
  ServoScene s;
  for (const auto& [pos, angle] : {std::pair{cv::Point2d(-2400, 1500), 40.0},
                                   std::pair{cv::Point2d(2100, -1800), -70.0}, std::pair{cv::Point2d(900, 600), 5.0}}) {
    const ServoResult r = s.run(pos, angle);
    std::cout << "[ figures  ] start " << pos << ": " << (r.succeeded ? "centred" : r.reason) << " in " << r.time_s
              << " s, " << r.frames << " frames, residual " << r.residual_px << " px / " << r.residual_um << " um\n";
    EXPECT_TRUE(r.succeeded) << r.reason;
    EXPECT_LE(r.residual_px, 0.5);
    EXPECT_LT(r.time_s, 10.0);
  }
}

TEST(SelectiveFov, RefusesWhenThePartIsNotThere) {
  ServoScene s;
  const auto empty = s.sim.with_objects({}, std::nullopt);
  stage::SimulatedStage st;
  ServoIO io;
  io.stage = &st;
  io.capture = [&] { return empty.render({0, 0}, 1); };
  io.wait = [&](double dt) { st.advance(dt); };
  track::MultiViewTracker tracker(empty.true_views());
  const int id = tracker.add_target(s.model);
  const ServoResult r = center_target(tracker, id, 2, io);
  EXPECT_FALSE(r.succeeded);
  EXPECT_NE(r.reason.find("not found"), std::string::npos) << r.reason;
  EXPECT_FALSE(st.moving());
}

TEST(SelectiveFov, RefusesACentringOutsideTravel) {
  ServoScene s;
  // Centring a part at plate x = 3000 needs the stage at x = -3000: outside.
  const ServoResult r = s.run({3000, 0}, 0);
  EXPECT_FALSE(r.succeeded);
  EXPECT_NE(r.reason.find("outside the travel"), std::string::npos) << r.reason;
}

}  // namespace
}  // namespace multiscope::control
