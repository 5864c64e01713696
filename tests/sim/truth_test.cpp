#include "multiscope/sim/truth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/sim/microscope.h"
#include "sim_helpers.h"

namespace multiscope::sim {
namespace {

using testing::flat_scene;
using testing::part_at;

// Pixels the part changed in the view (flat plate of 150).
cv::Rect touched(const cv::Mat& radiance) {
  cv::Mat changed = cv::abs(radiance - 150) > 1e-3;
  return cv::boundingRect(changed);
}

TEST(SimTruth, VisibilityAtTheViewEdges) {
  // High view of the paper rig: 640 px = 3070 um wide, the world origin at its centre.
  // The part at angle 0 is 1200 um long: its x extent is +-600 um (the leads
  // stay inside the length); it leaves the view through the right edge at x = 1535 um.
  const double right_edge_um = (640 - 0.5 - 319.5) * 14.39 / 3.0;
  // Cases 1 um from the edge test the truth; those 30 um (6 px) away also the rendering.
  struct Case {
    double x_um;
    Visibility high, low;
  } cases[] = {{0, Visibility::full, Visibility::full},
               {right_edge_um - 601, Visibility::full, Visibility::full},
               {right_edge_um - 630, Visibility::full, Visibility::full},
               {right_edge_um - 599, Visibility::partial, Visibility::full},
               {right_edge_um - 570, Visibility::partial, Visibility::full},
               {right_edge_um + 599, Visibility::partial, Visibility::full},
               {right_edge_um + 570, Visibility::partial, Visibility::full},
               {right_edge_um + 601, Visibility::none, Visibility::full},
               {right_edge_um + 630, Visibility::none, Visibility::full},
               {5000, Visibility::none, Visibility::partial},
               {9000, Visibility::none, Visibility::none}};
  for (const Case& k : cases) {
    const MicroscopeSimulator sim(paper_optics(), flat_scene(part_at(k.x_um, 0, 0)));
    const FrameTruth t = sim.truth({0, 0});
    EXPECT_EQ(t.objects[0].views[2].visibility, k.high) << k.x_um;
    EXPECT_EQ(t.objects[0].views[0].visibility, k.low) << k.x_um;
    // The rendering agrees: full = nothing at the border, none = nothing drawn.
    const bool near_edge = std::abs(std::abs(k.x_um - right_edge_um) - 600) < 5;
    for (int c : {0, 2}) {
      if (near_edge && c == 2) continue;
      const cv::Rect r = touched(sim.render_ideal(c, {0, 0}));
      const Visibility v = t.objects[0].views[size_t(c)].visibility;
      if (v == Visibility::none) {
        EXPECT_TRUE(r.empty()) << k.x_um << " view " << c;
      } else if (v == Visibility::partial) {
        EXPECT_TRUE(!r.empty() && (r.x == 0 || r.br().x == 640)) << k.x_um << " view " << c;
      } else {
        EXPECT_TRUE(r.x > 0 && r.br().x < 640) << k.x_um << " view " << c;
      }
    }
  }
  // The stage moves parts in and out of view: truth follows.
  const MicroscopeSimulator sim(paper_optics(), flat_scene(part_at(0, 0, 90)));
  EXPECT_EQ(sim.truth({0, 0}).objects[0].views[2].visibility, Visibility::full);
  EXPECT_EQ(sim.truth({0, 800}).objects[0].views[2].visibility, Visibility::partial);
  EXPECT_EQ(sim.truth({0, 2000}).objects[0].views[2].visibility, Visibility::none);
  EXPECT_EQ(sim.truth({0, 2000}).objects[0].views[0].visibility, Visibility::full);
}

TEST(SimTruth, PosesInWorldAndEveryView) {
  Scene s = flat_scene(part_at(100, -50, 30));
  s.parts.push_back(part_at(-700, 400, -120));
  s.parts[1].spec.name = "oscillator";
  Gripper g;
  g.x_um = -300, g.y_um = 900, g.angle_deg = 200, g.opening_um = 650;
  s.gripper = g;
  const MicroscopeSimulator sim(optics_preset("realistic"), s);
  const FrameTruth t = sim.truth({250, 125}, 42);
  EXPECT_EQ(t.frame_index, 42u);
  ASSERT_EQ(t.objects.size(), 3u);
  ASSERT_EQ(t.views.size(), 3u);
  EXPECT_EQ(t.objects[1].name, "oscillator");
  EXPECT_EQ(t.objects[1].index, 1);
  EXPECT_EQ(t.objects[0].world_um, cv::Point2d(350, 75));  // plate + stage
  EXPECT_EQ(t.objects[0].plate_um, cv::Point2d(100, -50));
  EXPECT_EQ(t.objects[2].kind, "gripper");
  EXPECT_EQ(t.objects[2].world_um, cv::Point2d(-300, 900));
  EXPECT_DOUBLE_EQ(t.objects[2].angle_deg, -160);  // wrapped to (-180, 180]
  for (const ObjectTruth& o : t.objects)
    for (size_t v = 0; v < 3; ++v) {
      const geometry::ViewGeometry& view = t.views[v];
      EXPECT_EQ(o.views[v].view, view.name);
      const cv::Point2d px = view.to_px(o.world_um);
      EXPECT_NEAR(o.views[v].center_px.x, px.x, 1e-9);
      EXPECT_NEAR(o.views[v].center_px.y, px.y, 1e-9);
      EXPECT_NEAR(std::remainder(o.views[v].angle_deg - o.angle_deg - view.rotation_deg(), 360.0), 0, 1e-9);
      EXPECT_NEAR(o.views[v].size_px.width, o.size_um.width / view.um_per_px(), 1e-9);
    }
}

TEST(SimTruth, JsonRoundTrip) {
  Scene s = flat_scene(part_at(100, -50, 30));
  s.gripper = Gripper{};
  const MicroscopeSimulator sim(optics_preset("realistic"), s);
  const FrameTruth t = sim.truth({12.5, -3}, 7);
  const nlohmann::json j = t;
  EXPECT_EQ(j["format"], "multiscope-sim-truth");
  EXPECT_EQ(j["frame"], 7);
  EXPECT_EQ(j["objects"][0]["views"][2]["visibility"], "full");
  EXPECT_EQ(j["objects"][1]["kind"], "gripper");
  EXPECT_TRUE(j["objects"][1].contains("opening_um"));
  EXPECT_FALSE(j["objects"][0].contains("opening_um"));
  const FrameTruth back = nlohmann::json::parse(j.dump()).get<FrameTruth>();
  EXPECT_EQ(back.frame_index, 7u);
  EXPECT_EQ(back.stage_um, t.stage_um);
  ASSERT_EQ(back.views.size(), 3u);
  EXPECT_EQ(back.views[1].name, t.views[1].name);
  EXPECT_EQ(back.views[1].px_from_um, t.views[1].px_from_um);
  ASSERT_EQ(back.objects.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.objects[i].kind, t.objects[i].kind);
    EXPECT_EQ(back.objects[i].world_um, t.objects[i].world_um);
    EXPECT_EQ(back.objects[i].opening_um, t.objects[i].opening_um);
    for (size_t v = 0; v < 3; ++v) {
      EXPECT_EQ(back.objects[i].views[v].center_px, t.objects[i].views[v].center_px);
      EXPECT_EQ(back.objects[i].views[v].visibility, t.objects[i].views[v].visibility);
      EXPECT_EQ(back.objects[i].views[v].opening_px, t.objects[i].views[v].opening_px);
    }
  }
  nlohmann::json bad = j;
  bad.erase("objects");
  EXPECT_THROW(bad.get<FrameTruth>(), InputError);
  bad = j;
  bad["objects"][0]["views"][0]["visibility"] = "mostly";
  EXPECT_THROW(bad.get<FrameTruth>(), InputError);
  bad = j;
  bad["version"] = 2;
  EXPECT_THROW(bad.get<FrameTruth>(), InputError);
}

}  // namespace
}  // namespace multiscope::sim
