#include "multiscope/sim/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/sim/shapes.h"

namespace multiscope::sim {
namespace {

double polygons_area(const std::vector<Polygon>& polys) {
  double a = 0;
  for (const Polygon& p : polys) a += std::abs(cv::contourArea(std::vector<cv::Point2f>(p.begin(), p.end())));
  return a;
}

TEST(SimScene, DefaultPartIsThePapersIc) {
  const Scene s = default_scene(5);
  ASSERT_EQ(s.parts.size(), 1u);
  EXPECT_EQ(s.parts[0].spec.width_um, 600);
  EXPECT_EQ(s.parts[0].spec.length_um, 1200);
  EXPECT_FALSE(s.gripper);
  const ObjectShape shape = part_shape(s.parts[0].spec);
  EXPECT_EQ(shape.size_um, cv::Size2d(1200, 600));  // length along x at angle 0
  EXPECT_GE(shape.layers.size(), 4u);               // leads, rim, top, marking, dimple
  // The silhouette: the body and 2 x 8 leads beyond its long sides.
  EXPECT_EQ(shape.silhouette.size(), 17u);
  double ymax = 0;
  for (const Polygon& p : shape.silhouette)
    for (const auto& q : p) ymax = std::max(ymax, std::abs(q.y));
  EXPECT_DOUBLE_EQ(ymax, 300 + 80);
}

TEST(SimScene, PartsAreProceduralAndDeterministicFromTheirSeed) {
  PartSpec a, b;
  a.seed = 11, b.seed = 11;
  const ObjectShape sa = part_shape(a), sb = part_shape(b);
  ASSERT_EQ(sa.layers.size(), sb.layers.size());
  for (size_t l = 0; l < sa.layers.size(); ++l) {
    EXPECT_EQ(sa.layers[l].radiance, sb.layers[l].radiance);
    EXPECT_EQ(sa.layers[l].polygons, sb.layers[l].polygons);
  }
  b.seed = 12;
  const ObjectShape sc = part_shape(b);
  const size_t marking = 3;  // leads, rim, top, marking, dimple
  EXPECT_NE(sa.layers[marking].polygons, sc.layers[marking].polygons);
  // Markings differ but keep a similar ink area.
  EXPECT_NEAR(polygons_area(sa.layers[marking].polygons) / polygons_area(sc.layers[marking].polygons), 1.0, 0.5);
  // Without marking the part is symmetric under a half turn.
  a.marking = false;
  for (const Layer& l : part_shape(a).layers)
    for (const Polygon& p : l.polygons)
      for (const auto& q : p) {
        bool mirrored = false;
        for (const Polygon& p2 : l.polygons)
          for (const auto& q2 : p2) mirrored = mirrored || (std::abs(q2.x + q.x) < 1e-9 && std::abs(q2.y + q.y) < 1e-9);
        EXPECT_TRUE(mirrored);
      }
}

TEST(SimScene, GripperJawsOpenAcrossItsAxis) {
  Gripper g;
  g.opening_um = 500;
  const ObjectShape s = gripper_shape(g);
  ASSERT_EQ(s.silhouette.size(), 2u);
  double inner = 1e9;
  for (const Polygon& jaw : s.silhouette)
    for (const auto& q : jaw) {
      inner = std::min(inner, std::abs(q.y));
      EXPECT_LE(q.x, 0.0);  // tips at x = 0, jaws behind
    }
  EXPECT_DOUBLE_EQ(inner, 250);
  EXPECT_EQ(s.size_um, cv::Size2d(g.jaw_length_um, 500 + 2 * g.jaw_width_um));
}

TEST(SimScene, BadInputIsAnInputError) {
  auto bad_part = [](auto change) {
    Scene s = default_scene();
    change(s.parts[0]);
    return s;
  };
  EXPECT_NO_THROW(validate(default_scene()));
  EXPECT_THROW(validate(bad_part([](PlacedPart& p) { p.spec.width_um = 0; })), InputError);
  EXPECT_THROW(validate(bad_part([](PlacedPart& p) { p.spec.length_um = -5; })), InputError);
  EXPECT_THROW(validate(bad_part([](PlacedPart& p) { p.spec.height_um = -1; })), InputError);
  EXPECT_THROW(validate(bad_part([](PlacedPart& p) { p.spec.lead_width_um = 0; })), InputError);
  EXPECT_THROW(validate(bad_part([](PlacedPart& p) { p.spec.lead_pitch_um = 50; })), InputError);
  EXPECT_THROW(validate(bad_part([](PlacedPart& p) { p.x_um = NAN; })), InputError);
  EXPECT_THROW(validate(bad_part([](PlacedPart& p) { p.angle_deg = INFINITY; })), InputError);
  Scene s = default_scene();
  s.gripper = Gripper{};
  EXPECT_NO_THROW(validate(s));
  s.gripper->opening_um = -1;
  EXPECT_THROW(validate(s), InputError);
  s.gripper = Gripper{};
  s.gripper->tip_width_um = s.gripper->jaw_width_um + 1;
  EXPECT_THROW(validate(s), InputError);
  s.gripper = Gripper{};
  s.gripper->jaw_length_um = 0;
  EXPECT_THROW(validate(s), InputError);
  s = default_scene();
  s.plate.contrast_grey = -1;
  EXPECT_THROW(validate(s), InputError);
  s.plate.contrast_grey = 10, s.plate.cached_travel_um = 1e6;
  EXPECT_THROW(validate(s), InputError);
  // The simulator validates what it is given, and what it is asked.
  s = default_scene();
  s.parts[0].spec.width_um = 0;
  EXPECT_THROW(MicroscopeSimulator(paper_optics(), s), InputError);
  s = default_scene();
  s.plate.contrast_grey = 0;
  const MicroscopeSimulator sim(paper_optics(), s);
  EXPECT_THROW(sim.render_view(3, {0, 0}, 0), InputError);
  EXPECT_THROW(sim.render_view(-1, {0, 0}, 0), InputError);
  EXPECT_THROW(sim.render({NAN, 0}, 0), InputError);
  std::vector<PlacedPart> parts = s.parts;
  parts[0].spec.length_um = 0;
  EXPECT_THROW(sim.with_objects(parts, std::nullopt), InputError);
  try {
    validate(bad_part([](PlacedPart& p) { p.spec.width_um = 0; }));
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("width_um"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace multiscope::sim
