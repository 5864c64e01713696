// The pick-and-place plan: its legs and waypoints, the wrist's choice of the
// part's nearer end, and the plans refused for a neighbour in the jaws' way,
// an occupied goal or a turn past the wrist's reach.
#include "multiscope/control/assembly_plan.h"

#include <gtest/gtest.h>

#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::control {
namespace {

PartFootprint ic(const std::string& name, cv::Point2d at, double angle_deg = 0) {
  PartFootprint p;
  p.name = name, p.center_um = at, p.angle_deg = angle_deg;
  return p;
}

TEST(AssemblyPlan, LegsRunFromAboveThePartToAboveTheGoal) {
  const AssemblyPlan plan = plan_assembly(ic("IC", {0, 0}), {{1500, 400}, 30}, 0, {});
  ASSERT_TRUE(plan.ok) << plan.why;
  const std::vector<std::string> names = {"approach", "descend", "close",   "lift",
                                          "travel",   "lower",   "release", "retract"};
  ASSERT_EQ(plan.legs.size(), names.size());
  for (size_t i = 0; i < names.size(); ++i) EXPECT_EQ(plan.legs[i].name, names[i]);
  const PlanLeg& approach = plan.legs[0];
  // The part's centre 650 um behind the tips, the jaws along it, open 100 um past its 760 um outline each side.
  EXPECT_NEAR(approach.to.tip_um.x, 650, 1e-9);
  EXPECT_NEAR(approach.to.tip_um.y, 0, 1e-9);
  EXPECT_DOUBLE_EQ(approach.to.wrist_deg, 0);
  EXPECT_DOUBLE_EQ(approach.to.jaw_width_um, 960);
  // The grip between the leads' top (100) and the top (300); safe: the held part's base 150 um over every top.
  EXPECT_DOUBLE_EQ(plan.legs[1].to.height_um, 200);
  EXPECT_DOUBLE_EQ(approach.to.height_um, 300 + 150 + 200);
  EXPECT_EQ(plan.legs[1].precondition, Precondition::aligned);
  EXPECT_EQ(plan.legs[3].precondition, Precondition::gripped);
  EXPECT_TRUE(std::isnan(plan.legs[1].to.jaw_width_um));  // descending does not move the jaws
  EXPECT_LT(plan.legs[2].to.jaw_width_um, 600);           // closing aims past the part: the jaws stop on it
  EXPECT_DOUBLE_EQ(plan.grip_width_um, 600);
  // At the goal the wrist is turned to 30 degrees, the tips 650 um ahead of the goal along it.
  const PlanLeg& travel = plan.legs[4];
  EXPECT_DOUBLE_EQ(travel.to.wrist_deg, 30);
  EXPECT_NEAR(travel.to.tip_um.x, 1500 + 650 * std::cos(30 * M_PI / 180), 1e-9);
  EXPECT_NEAR(travel.to.tip_um.y, 400 - 650 * std::sin(30 * M_PI / 180), 1e-9);
  EXPECT_TRUE(plan.legs[5].fine);
  EXPECT_FALSE(plan.legs[4].fine);
}

TEST(AssemblyPlan, TheWristTurnsToThePartsNearerEnd) {
  // At 170 degrees the part is gripped with the wrist at -10, the part held half a turn round.
  const AssemblyPlan plan = plan_assembly(ic("IC", {0, 0}, 170), {{0, 2000}, 45}, 0, {});
  ASSERT_TRUE(plan.ok) << plan.why;
  EXPECT_DOUBLE_EQ(plan.legs[0].to.wrist_deg, -10);
  EXPECT_DOUBLE_EQ(plan.grip_turn_deg, 180);
  EXPECT_DOUBLE_EQ(plan.legs[4].to.wrist_deg, 45 - 180);  // the part at 45 again
}

TEST(AssemblyPlan, ANeighbourInTheJawsWayOrOnTheGoalRefusesThePlan) {
  // A neighbour 900 um to the side (y 520..1280 with its leads) lies under the open +y jaw (y 480..700).
  AssemblyPlan p = plan_assembly(ic("IC", {0, 0}), {{3000, 0}, 0}, 0, {ic("IC-2", {-400, 900})});
  EXPECT_FALSE(p.ok);
  EXPECT_EQ(p.why, "part 'IC-2' is in the jaws' way at the grip");
  EXPECT_TRUE(p.legs.empty());
  p = plan_assembly(ic("IC", {0, 0}), {{3000, 100}, 0}, 0, {ic("IC-2", {3000, 0})});
  EXPECT_EQ(p.why, "the goal is occupied by part 'IC-2'");
  // Clear of both: 2 mm away.
  EXPECT_TRUE(plan_assembly(ic("IC", {0, 0}), {{3000, 0}, 0}, 0, {ic("IC-2", {0, -2000})}).ok);
}

TEST(AssemblyPlan, ATurnPastTheWristsReachRefusesThePlan) {
  GripperReach r;
  r.wrist_min_deg = -20, r.wrist_max_deg = 20;
  const AssemblyPlan p = plan_assembly(ic("IC", {0, 0}), {{1000, 0}, 90}, 0, {}, r);
  EXPECT_FALSE(p.ok);
  EXPECT_EQ(p.why, "the wrist cannot turn to the goal's angle");
}

TEST(AssemblyPlan, ABadPartOrGoalIsAnInputError) {
  PartFootprint bad = ic("IC", {0, 0});
  bad.lead_top_um = 400;  // over its top
  EXPECT_THROW(plan_assembly(bad, {{0, 0}, 0}, 0, {}), InputError);
  EXPECT_THROW(plan_assembly(ic("IC", {0, 0}), {{NAN, 0}, 0}, 0, {}), InputError);
}

}  // namespace
}  // namespace multiscope::control
