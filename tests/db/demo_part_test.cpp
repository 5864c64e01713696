// A fresh set-up gets the demo's IC, taught from the simulator, once.
#include "multiscope/db/demo_part.h"

#include <gtest/gtest.h>

#include "db_test_util.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::db {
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
  std::vector<rig::ViewGeometry> views;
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
