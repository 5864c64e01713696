// The simulator's grip: a part held between closed jaws moves with the
// gripper and lands where it is let go; a grip that misses leaves it; a jaw
// coming down on it pushes it away; a part gripped askew slips out; the
// plate stops the jaws. Also through the simulated manipulator, whose jaws
// are blocked by what the world says lies between them.
#include "multiscope/sim/gripping.h"

#include <gtest/gtest.h>

#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/sim/shapes.h"
#include "multiscope/stage/simulated_manipulator.h"
#include "sim_helpers.h"

namespace multiscope::sim {
namespace {

using testing::part_at;

// The default IC (1200 x 600 um, top 300 um, leads' top 100 um) at the plate's origin.
Scene one_ic(double angle_deg = 0) {
  Scene s;
  s.plate.contrast_grey = 0;
  s.parts = {part_at(0, 0, angle_deg)};
  return s;
}

// Jaws along x with the IC's centre 700 um behind their tips, underside at z_um.
Gripper over_ic(const GrippingWorld& w, double z_um, double opening_um, double dy_um = 0) {
  return w.gripper_at({700, dy_um, z_um + 1000}, 0, opening_um);  // the mount puts arm z 0 at world z -1000
}

bool has(const std::vector<GripEvent>& events, GripEventKind k) {
  for (const GripEvent& e : events)
    if (e.kind == k) return true;
  return false;
}

TEST(Gripping, AHeldPartMovesWithTheGripperAndLandsWhereItIsLetGo) {
  GrippingWorld w(one_ic());
  EXPECT_TRUE(w.update(over_ic(w, 150, 800), {0, 0, 0}).empty());
  EXPECT_DOUBLE_EQ(w.contact_width_um({700, 0, 1150}), 600);  // closing meets the body's 600 um
  const std::vector<GripEvent> closed = w.update(over_ic(w, 150, 600), {0, 0, 0});
  ASSERT_TRUE(has(closed, GripEventKind::grasped));
  ASSERT_EQ(w.held(), 0);
  // Lift 300 um, carry 500 um along x and 200 along y, turn the wrist 30 degrees; the stage sits elsewhere.
  Gripper g = w.gripper_at({1200, 200, 1450}, 30, 600);
  EXPECT_TRUE(w.update(g, {100, -50, 0}).empty());
  const PlacedPart& p = w.scene().parts[0];
  const cv::Point2d expected = apply(world_from_local({g.x_um, g.y_um}, 30), {-700, 0}) - cv::Point2d(100, -50);
  EXPECT_NEAR(p.x_um, expected.x, 1e-9);
  EXPECT_NEAR(p.y_um, expected.y, 1e-9);
  EXPECT_NEAR(p.angle_deg, 30, 1e-9);
  EXPECT_NEAR(p.z_um, 300, 1e-9);
  g.opening_um = 700;
  const std::vector<GripEvent> opened = w.update(g, {100, -50, 0});
  ASSERT_TRUE(has(opened, GripEventKind::released));
  EXPECT_FALSE(w.held().has_value());
  EXPECT_NEAR(w.scene().parts[0].x_um, expected.x, 1e-9);
  EXPECT_DOUBLE_EQ(w.scene().parts[0].z_um, 0);
}

TEST(Gripping, ClosingTooHighOrBesideThePartMissesIt) {
  GrippingWorld w(one_ic());
  // 320 um up, the jaws pass over the part's top (300 um).
  EXPECT_DOUBLE_EQ(w.contact_width_um({700, 0, 1320}), 0);
  w.update(over_ic(w, 320, 800), {0, 0, 0});
  EXPECT_TRUE(w.update(over_ic(w, 320, 100), {0, 0, 0}).empty());
  // 1.5 mm to the side: nothing between the jaws.
  w.update(over_ic(w, 150, 800, 1500), {0, 0, 0});
  EXPECT_TRUE(w.update(over_ic(w, 150, 100, 1500), {0, 0, 0}).empty());
  EXPECT_FALSE(w.held().has_value());
  EXPECT_EQ(w.scene().parts[0].x_um, 0);
  EXPECT_EQ(w.scene().parts[0].y_um, 0);
}

TEST(Gripping, BelowTheLeadsTopTheJawsCloseOnTheLeads) {
  GrippingWorld w(one_ic());
  w.update(over_ic(w, 50, 900), {0, 0, 0});
  EXPECT_DOUBLE_EQ(w.contact_width_um({700, 0, 1050}), 760);  // 600 um body and 80 um of leads each side
}

TEST(Gripping, AJawComingDownOnThePartPushesItAway) {
  GrippingWorld w(one_ic());
  // 500 um off-centre (the tips' midpoint at y -500) the +y jaw spans y -100..120, over the part's body (-300..300).
  EXPECT_TRUE(w.update(over_ic(w, 1000, 800, -500), {0, 0, 0}).empty());  // well above it
  const std::vector<GripEvent> down = w.update(over_ic(w, 150, 800, -500), {0, 0, 0});
  ASSERT_TRUE(has(down, GripEventKind::pushed));
  const PlacedPart& p = w.scene().parts[0];
  // It ends on the jaw's far side, turned: its body's near edge, once under the jaw's inner face (y -100), past y 0.
  EXPECT_GT(p.y_um - 300, 0);
  EXPECT_NEAR(p.angle_deg, 4, 1e-9);
  EXPECT_TRUE(w.update(over_ic(w, 150, 800, -500), {0, 0, 0}).empty());  // clear of it now
}

TEST(Gripping, APartGrippedAskewSlipsOutWhenLifted) {
  GrippingWorld w(one_ic(15));
  w.update(over_ic(w, 150, 900), {0, 0, 0});
  const double width = w.contact_width_um({700, 0, 1150});
  EXPECT_GT(width, 600);  // skewed, it spans more than its width
  const std::vector<GripEvent> closed = w.update(over_ic(w, 150, width), {0, 0, 0});
  ASSERT_TRUE(has(closed, GripEventKind::grasped));
  EXPECT_TRUE(has(w.update(over_ic(w, 400, width), {0, 0, 0}), GripEventKind::slipped));
  EXPECT_FALSE(w.held().has_value());
  EXPECT_DOUBLE_EQ(w.scene().parts[0].z_um, 0);
}

TEST(Gripping, APartGrippedByTooLittleOfItsSideStopsTheJawsButSlipsOut) {
  GrippingWorld w(one_ic());
  // 280 um up, the jaws cover 20 um of the body's side, under the 60 they need.
  w.update(over_ic(w, 280, 800), {0, 0, 0});
  EXPECT_DOUBLE_EQ(w.contact_width_um({700, 0, 1280}), 600);
  ASSERT_TRUE(has(w.update(over_ic(w, 280, 600), {0, 0, 0}), GripEventKind::grasped));
  EXPECT_TRUE(has(w.update(over_ic(w, 500, 600), {0, 0, 0}), GripEventKind::slipped));
  EXPECT_DOUBLE_EQ(w.scene().parts[0].z_um, 0);
}

TEST(Gripping, WithinTheToleranceTheJawsSquareThePart) {
  GrippingWorld w(one_ic(5));
  w.update(over_ic(w, 150, 900), {0, 0, 0});
  w.update(over_ic(w, 150, w.contact_width_um({700, 0, 1150})), {0, 0, 0});
  ASSERT_EQ(w.held(), 0);
  EXPECT_NEAR(w.scene().parts[0].angle_deg, 0, 1e-9);
}

TEST(Gripping, ThePlateStopsTheJawsAndSaysSo) {
  GrippingWorld w(one_ic());
  const std::vector<GripEvent> e = w.update(w.gripper_at({3000, 0, 700}, 0, 600), {0, 0, 200});
  ASSERT_TRUE(has(e, GripEventKind::hit_plate));
  EXPECT_DOUBLE_EQ(w.scene().gripper->z_um, -200);  // the plate, 200 um down with the stage's z
  EXPECT_TRUE(w.update(w.gripper_at({3000, 0, 650}, 0, 600), {0, 0, 200}).empty());  // said once
}

TEST(Gripping, BadMountOrRulesAreRefused) {
  GripRules r;
  r.jaw_thickness_um = 0;
  EXPECT_THROW(GrippingWorld(one_ic(), {}, r), InputError);
  GripperMount m;
  m.z_origin_um = std::nan("");
  EXPECT_THROW(GrippingWorld(one_ic(), m), InputError);
}

// The manipulator and the world together, as the simulator runs them: each
// 10 ms the world is told where the manipulator is.
TEST(Gripping, TheManipulatorsJawsAreBlockedByThePartTheWorldHolds) {
  GrippingWorld w(one_ic());
  stage::SimulatedManipulator m(stage::SimulatedManipulator::default_travel(), {}, {}, {700, 0, 1150}, 800);
  m.set_contact([&](const stage::StagePosition& p) { return w.contact_width_um(p); });
  auto sync = [&] { return w.update(w.gripper_at(m.position(), m.wrist_angle_deg(), m.jaw_width_um()), {0, 0, 0}); };
  sync();
  stage::JawRequest close;
  close.width_um = 300;
  auto grip = m.set_jaws(close);
  bool grasped = false;
  for (int i = 0; i < 300 && grip.wait_for(std::chrono::seconds(0)) != std::future_status::ready; ++i) {
    m.advance(0.01);
    grasped = has(sync(), GripEventKind::grasped) || grasped;
  }
  const stage::JawResult r = grip.get();
  EXPECT_TRUE(r.blocked);
  EXPECT_DOUBLE_EQ(r.width_um, 600);
  EXPECT_TRUE(grasped);
  stage::MoveRequest lift;
  lift.target = {700, 0, 1650};
  auto up = m.move_to(lift);
  for (int i = 0; i < 300 && up.wait_for(std::chrono::seconds(0)) != std::future_status::ready; ++i) {
    m.advance(0.01);
    sync();
  }
  EXPECT_NEAR(w.scene().parts[0].z_um, 500, 0.01);
}

TEST(Gripping, ASiteIsPrintedOnThePlateAndInTheTruth) {
  Scene s;
  s.plate.contrast_grey = 0;
  Site site;
  site.name = "socket-A";
  site.x_um = 400;
  s.sites = {site};
  const MicroscopeSimulator sim(paper_optics(), s);
  const cv::Mat img = sim.render_ideal(0, {0, 0});
  const FrameTruth t = sim.truth({0, 0});
  ASSERT_EQ(t.objects.size(), 1u);
  EXPECT_EQ(t.objects[0].kind, "site");
  EXPECT_EQ(t.objects[0].name, "socket-A");
  const cv::Point2d c = t.objects[0].views[0].center_px;
  const double upp = sim.optics().cameras[0].truth.um_per_px();
  // The inside is plate; the line, 15 um outside the footprint's long edge (y + 400 um), is darker.
  EXPECT_NEAR(img.at<float>(int(std::lround(c.y)), int(std::lround(c.x))), 150, 1e-3);
  const double line_px = c.y + (400 + 15) / upp;
  EXPECT_LT(img.at<float>(int(std::lround(line_px)), int(std::lround(c.x))), 130);
  s.sites.push_back(site);
  EXPECT_THROW(validate(s), InputError);  // a name used twice
}

}  // namespace
}  // namespace multiscope::sim
