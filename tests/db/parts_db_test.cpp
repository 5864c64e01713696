// Parts and their models: stored, read back, replaced, removed.
#include "multiscope/db/parts_db.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "db_test_util.h"
#include "multiscope/common/error.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/match/ncc_search.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::db {
namespace {

using Parts = testing::ScratchDir;

NewPart chip(const std::string& name) {
  return {.name = name,
          .description = "a test chip",
          .size_um = {800, 400},
          .grasp_um = cv::Point2d(-120.5, 30),
          .notes = "handle with care"};
}

TEST_F(Parts, AddedPartsReadBackAndListByName) {
  PartsDb db = PartsDb::open(file("p.sqlite"));
  db.add(chip("zeta"));
  db.add({.name = "alpha", .size_um = {100, 50}});
  const Part z = db.get("zeta");
  EXPECT_EQ(z.name, "zeta");
  EXPECT_EQ(z.description, "a test chip");
  EXPECT_EQ(z.size_um, cv::Size2d(800, 400));
  ASSERT_TRUE(z.grasp_um);
  EXPECT_EQ(*z.grasp_um, cv::Point2d(-120.5, 30));
  EXPECT_EQ(z.notes, "handle with care");
  EXPECT_EQ(z.created_utc.size(), std::string("2026-01-01T00:00:00Z").size()) << z.created_utc;
  EXPECT_FALSE(z.models);
  EXPECT_FALSE(db.get("alpha").grasp_um);
  const auto all = db.list();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "alpha");
  EXPECT_EQ(all[1].name, "zeta");
  EXPECT_TRUE(all[1].zooms.empty());
  EXPECT_FALSE(db.find("nothing"));
}

TEST_F(Parts, ADuplicateNameIsAnErrorAndChangesNothing) {
  PartsDb db = PartsDb::open(file("p.sqlite"));
  db.add(chip("IC"));
  NewPart again = chip("IC");
  again.description = "another";
  try {
    db.add(again);
    ADD_FAILURE() << "a duplicate name was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'IC'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("already"), std::string::npos) << e.what();
  }
  ASSERT_EQ(db.list().size(), 1u);
  EXPECT_EQ(db.get("IC").description, "a test chip");
}

TEST_F(Parts, BadPartsAreRefused) {
  PartsDb db = PartsDb::open(file("p.sqlite"));
  EXPECT_THROW(db.add({.name = "", .size_um = {1, 1}}), InputError);
  EXPECT_THROW(db.add({.name = " padded", .size_um = {1, 1}}), InputError);
  EXPECT_THROW(db.add({.name = "flat", .size_um = {100, 0}}), InputError);
  EXPECT_THROW(db.add({.name = "nan", .size_um = {NAN, 10}}), InputError);
  EXPECT_THROW(db.add({.name = "g", .size_um = {1, 1}, .grasp_um = cv::Point2d(INFINITY, 0)}), InputError);
  EXPECT_TRUE(db.list().empty());
  EXPECT_THROW(db.remove("nobody"), InputError);
  EXPECT_THROW(db.get("nobody"), InputError);
  EXPECT_THROW(db.set_models("nobody", TaughtModels{.angle_deg = 0, .views = {ViewModel{.model_file = "x"}}}),
               InputError);
}

TEST_F(Parts, HeightsAndLeadSpanReadBackAndBadOnesAreRefused) {
  PartsDb db = PartsDb::open(file("p.sqlite"));
  NewPart ic{.name = "IC", .size_um = {1200, 600}, .shape = PartShape{300, 100, 760}};
  db.add(ic);
  db.add(chip("bare"));
  const std::optional<PartShape> s = db.get("IC").shape;
  ASSERT_TRUE(s);
  EXPECT_EQ(s->height_um, 300);
  EXPECT_EQ(s->lead_height_um, 100);
  EXPECT_EQ(s->lead_span_um, 760);
  EXPECT_FALSE(db.get("bare").shape);
  db.set_shape("bare", {200, 0, 400});
  EXPECT_EQ(db.get("bare").shape->height_um, 200);
  const auto refused = [&](PartShape shape, const std::string& what) {
    try {
      db.set_shape("bare", shape);
      ADD_FAILURE() << what << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
    EXPECT_EQ(db.get("bare").shape->height_um, 200) << "the part changed";
  };
  refused({0, 0, 400}, "height must be positive");
  refused({200, 250, 400}, "lead height");
  refused({200, -1, 400}, "lead height");
  refused({200, 50, 399}, "lead span must be at least the body's width");
  refused({NAN, 50, 500}, "height must be positive");
  EXPECT_THROW(db.set_shape("nobody", {200, 0, 400}), InputError);
  ic.name = "IC2", ic.shape->lead_span_um = 10;
  EXPECT_THROW(db.add(ic), InputError);
  EXPECT_FALSE(db.contains("IC2"));
}

// The IC taught at the origin of the paper rig, to store and read back.
struct TaughtIc {
  sim::MicroscopeSimulator sim{sim::optics_preset("paper"), sim::default_scene(4)};
  std::vector<cv::Mat> frames = sim.render({0, 0}, 0);
  TaughtModels models =
      teach_from_region_um("IC", frames, sim.true_views(), testing::ic_region_um(sim.scene().parts[0]), {1200, 600});
};

TEST_F(Parts, StoredModelsReadBackByteForByteAndMatchAsTheOriginals) {
  const TaughtIc ic;
  ASSERT_EQ(ic.models.views.size(), 3u);
  {
    PartsDb db = PartsDb::open(file("p.sqlite"));
    db.add(chip("IC"));
    db.set_models("IC", ic.models);
  }
  const PartsDb db = PartsDb::open(file("p.sqlite"), PartsDb::Access::read_only);
  const Part p = db.get("IC");
  ASSERT_TRUE(p.models);
  EXPECT_EQ(p.models->angle_deg, ic.models.angle_deg);
  ASSERT_EQ(p.models->views.size(), 3u);
  EXPECT_EQ(db.list()[0].zooms, (std::vector<double>{1.0, 1.5, 3.0}));
  // A fresh frame: the part elsewhere under the stage.
  const cv::Point2d stage(230, -140);
  const auto frames = ic.sim.render(stage, 9);
  const track::TargetModel stored = to_target_model(p, ic.sim.true_views());
  for (size_t v = 0; v < 3; ++v) {
    const ViewModel& a = ic.models.views[v];
    const ViewModel& b = p.models->views[v];
    EXPECT_EQ(b.view_name, a.view_name);
    EXPECT_EQ(b.view_index, a.view_index);
    EXPECT_EQ(b.zoom, a.zoom);
    EXPECT_EQ(b.model_file, a.model_file);
    EXPECT_EQ(b.source_png, a.source_png);
    EXPECT_EQ(b.mask_png, a.mask_png);
    EXPECT_EQ(b.model_size_px, a.model_size_px);
    EXPECT_EQ(b.center_offset_px, a.center_offset_px);
    EXPECT_NEAR(b.region_px.center.x, a.region_px.center.x, 1e-4);
    EXPECT_NEAR(b.region_px.center.y, a.region_px.center.y, 1e-4);
    EXPECT_NEAR(b.region_px.size.width, a.region_px.size.width, 1e-4);
    EXPECT_NEAR(b.region_px.angle, a.region_px.angle, 1e-4);
    // The stored frame is the frame the model was cut from, losslessly.
    const cv::Mat src =
        cv::imdecode(std::vector<uchar>(b.source_png.begin(), b.source_png.end()), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(cv::norm(src, ic.frames[v], cv::NORM_INF), 0);
    // The stored model finds exactly what the original finds.
    const match::NccModel original = match::NccModel::deserialize(a.model_file);
    ASSERT_TRUE(stored.per_view[v]);
    const auto m0 = testing::best_match(original, frames[v]);
    const auto m1 = testing::best_match(*stored.per_view[v], frames[v]);
    ASSERT_TRUE(m0 && m1);
    EXPECT_EQ(m1->x, m0->x);
    EXPECT_EQ(m1->y, m0->y);
    EXPECT_EQ(m1->angle_deg, m0->angle_deg);
    EXPECT_EQ(m1->score, m0->score);
    EXPECT_GT(m1->score, 90);
  }
}

TEST_F(Parts, NewModelsReplaceTheOldAndRemovingTakesThemAlong) {
  const TaughtIc ic;
  PartsDb db = PartsDb::open(file("p.sqlite"));
  db.add(chip("IC"));
  db.set_models("IC", ic.models);
  TaughtModels fewer = ic.models;
  fewer.views.erase(fewer.views.begin());
  fewer.angle_deg = 12;
  db.set_models("IC", fewer);
  const Part p = db.get("IC");
  ASSERT_TRUE(p.models);
  EXPECT_EQ(p.models->views.size(), 2u);
  EXPECT_EQ(p.models->angle_deg, 12);
  db.remove("IC");
  EXPECT_FALSE(db.contains("IC"));
  EXPECT_EQ(db.connection().query_int("SELECT count(*) FROM part_models"), 0);
}

TEST_F(Parts, AddIfMissingAddsOnce) {
  const TaughtIc ic;
  PartsDb db = PartsDb::open(file("p.sqlite"));
  EXPECT_TRUE(db.add_if_missing(chip("IC"), ic.models));
  NewPart other = chip("IC");
  other.description = "second";
  EXPECT_FALSE(db.add_if_missing(other, ic.models));
  EXPECT_EQ(db.get("IC").description, "a test chip");
  EXPECT_EQ(db.list()[0].zooms.size(), 3u);
}

TEST_F(Parts, AStoredPartDrivesTheTracker) {
  const TaughtIc ic;
  {
    PartsDb db = PartsDb::open(file("p.sqlite"));
    db.add_if_missing({.name = "IC", .size_um = {1200, 600}}, ic.models);
  }
  const Part p = PartsDb::open(file("p.sqlite"), PartsDb::Access::read_only).get("IC");
  track::MultiViewTracker tracker(ic.sim.true_views());
  tracker.add_target(to_target_model(p, ic.sim.true_views()));
  const cv::Point2d stage(-310, 180);
  const track::TrackFrame f = tracker.update(ic.sim.render(stage, 3), 0.0);
  ASSERT_EQ(f.targets.size(), 1u);
  ASSERT_TRUE(f.targets[0].tracked);
  const sim::FrameTruth truth = ic.sim.truth(stage, 3);
  EXPECT_LT(cv::norm(f.targets[0].um - truth.objects[0].world_um), 1.0) << f.targets[0].um;
  for (size_t v = 0; v < 3; ++v) EXPECT_TRUE(f.targets[0].views[v].used) << "view " << v;
}

TEST_F(Parts, ModelsOfOtherMagnificationsFitNoView) {
  const TaughtIc ic;
  PartsDb db = PartsDb::open(file("p.sqlite"));
  db.add_if_missing({.name = "IC", .size_um = {1200, 600}}, ic.models);
  std::vector<geometry::ViewGeometry> views = ic.sim.true_views();
  for (auto& v : views) v.zoom *= 2.5;
  try {
    to_target_model(db.get("IC"), views);
    ADD_FAILURE() << "models of other zooms were used";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fit no view"), std::string::npos) << e.what();
  }
  db.add({.name = "untaught", .size_um = {10, 10}});
  EXPECT_THROW(to_target_model(db.get("untaught"), views), InputError);
}

}  // namespace
}  // namespace multiscope::db
