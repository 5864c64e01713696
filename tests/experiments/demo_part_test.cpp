// A fresh set-up gets the demo's IC, taught from the simulator, once.
#include "experiments/demo_part.h"

#include <gtest/gtest.h>

#include "db/db_test_util.h"
#include "multiscope/control/selective_fov.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/stage/simulated_stage.h"

namespace multiscope::db {
using experiments::ensure_demo_part;
using experiments::kDemoPartName;
namespace {

using DemoPart = testing::ScratchDir;

TEST_F(DemoPart, AFreshDatabaseGetsTheIcOnceAndItIsFoundWhereItIs) {
  const rig::RigConfig rig = rig::rig_preset("paper");
  const sim::MicroscopeSimulator simulator(sim::optics_preset("paper"), sim::default_scene(1));
  PartsDb db = PartsDb::open(file("fresh.sqlite"));
  EXPECT_TRUE(ensure_demo_part(db, rig, simulator));
  EXPECT_FALSE(ensure_demo_part(db, rig, simulator));
  ASSERT_EQ(db.list().size(), 1u);
  const Part p = db.get(kDemoPartName);
  EXPECT_EQ(p.size_um, cv::Size2d(1200, 600));
  ASSERT_TRUE(p.models);
  ASSERT_EQ(p.models->views.size(), 3u);
  std::vector<geometry::ViewGeometry> views;
  for (const auto& c : rig.cameras) views.push_back(c.geometry);
  const track::TargetModel t = to_target_model(p, views);
  const cv::Point2d stage(260, -190);
  const auto frames = simulator.render(stage, 2);
  const sim::FrameTruth truth = simulator.truth(stage, 2);
  for (size_t v = 0; v < 3; ++v) {
    ASSERT_TRUE(t.per_view[v]);
    const auto m = testing::best_match(*t.per_view[v], frames[v]);
    ASSERT_TRUE(m) << "view " << v;
    const cv::Point2d c = testing::part_center(*m, t.center_offset_px[v]);
    EXPECT_LT(cv::norm(c - truth.objects[0].views[v].center_px), 0.5) << "view " << v << " at " << c;
  }
}

// The selective-field-of-view task centres the IC with the database's models.
TEST_F(DemoPart, TheStoredIcDrivesSelectiveFieldOfView) {
  const rig::RigConfig rig = rig::rig_preset("paper");
  const sim::MicroscopeSimulator simulator(sim::optics_preset("paper"), sim::default_scene(1));
  {
    PartsDb db = PartsDb::open(file("fresh.sqlite"));
    ensure_demo_part(db, rig, simulator);
  }
  std::vector<geometry::ViewGeometry> views;
  for (const auto& c : rig.cameras) views.push_back(c.geometry);
  const track::TargetModel model =
      to_target_model(PartsDb::open(file("fresh.sqlite"), PartsDb::Access::read_only).get("IC"), views);
  sim::PlacedPart p = simulator.scene().parts[0];
  p.x_um = 900, p.y_um = 600, p.angle_deg = 5;
  const sim::MicroscopeSimulator scene = simulator.with_objects({p}, std::nullopt);
  stage::SimulatedStage st;
  uint64_t frame = 0;
  control::ServoIO io;
  io.stage = &st;
  io.capture = [&] {
    const stage::StagePosition s = st.position();
    return scene.render({s.x_um, s.y_um}, ++frame);
  };
  io.wait = [&](double dt) { st.advance(dt); };
  track::MultiViewTracker tracker(views);
  const int id = tracker.add_target(model);
  const control::ServoResult r = control::center_target(tracker, id, rig.reference_camera(), io);
  EXPECT_TRUE(r.succeeded) << r.reason;
  EXPECT_LE(r.residual_px, 0.5);
}

TEST_F(DemoPart, AnExistingIcIsLeftAlone) {
  PartsDb db = PartsDb::open(file("mine.sqlite"));
  db.add({.name = "IC", .description = "my own", .size_um = {1000, 500}});
  EXPECT_FALSE(ensure_demo_part(db, rig::rig_preset("paper"),
                                sim::MicroscopeSimulator(sim::optics_preset("paper"), sim::default_scene(1))));
  EXPECT_EQ(db.get("IC").description, "my own");
  EXPECT_FALSE(db.get("IC").models);
}

}  // namespace
}  // namespace multiscope::db
