// The gripper's path from its two jaws' tracked corners: tip, direction and
// opening; the path predicted between frames; one jaw lost; bad time.
#include "multiscope/track/gripper_path.h"

#include <gtest/gtest.h>

#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::track {
namespace {

// The jaws' tracked states for a gripper with its tip at `tip`, turned angle_deg, opening `opening_um`.
std::pair<TargetState, TargetState> jaws(cv::Point2d tip, double angle_deg, double opening_um) {
  TargetState plus, minus;
  const cv::Point2d n = jaw_normal(angle_deg);
  plus.tracked = minus.tracked = true;
  plus.um = tip + n * (opening_um / 2), minus.um = tip - n * (opening_um / 2);
  plus.angle_deg = minus.angle_deg = angle_deg;
  return {plus, minus};
}

TEST(GripperPath, TheTipIsBetweenTheJawsAndTheOpeningAcrossThem) {
  GripperPathEstimator path;
  const auto [plus, minus] = jaws({120, -40}, 30, 640);
  const GripperEstimate e = path.update(0, plus, minus, 275);
  EXPECT_TRUE(e.tracked);
  EXPECT_EQ(e.jaws_seen, 2);
  EXPECT_NEAR(e.tip_um.x, 120, 1e-9);
  EXPECT_NEAR(e.tip_um.y, -40, 1e-9);
  EXPECT_NEAR(e.angle_deg, 30, 1e-9);
  EXPECT_NEAR(e.opening_um, 640, 1e-9);
  EXPECT_NEAR(e.z_um, 275, 1e-9);
  // The +y jaw at 90 degrees lies along +x of the world (y down on screen, turned counter-clockwise).
  EXPECT_NEAR(jaw_normal(90).x, 1, 1e-12);
}

TEST(GripperPath, AMovingClosingGripperIsPredictedBetweenFrames) {
  GripperPathEstimator path;
  // 600 um/s along x, 300 um/s down in z, closing at 200 um/s, 30 frames a second.
  auto at = [](double t) { return cv::Point3d(600 * t, 50, 900 - 300 * t); };
  for (int i = 0; i <= 30; ++i) {
    const double t = i / 30.0;
    const auto [plus, minus] = jaws({at(t).x, at(t).y}, -15, 800 - 200 * t);
    path.update(t, plus, minus, at(t).z);
  }
  const double t = 1.0 + 0.5 / 30;  // half a frame on
  const GripperEstimate p = path.predict(t);
  EXPECT_FALSE(p.tracked);
  EXPECT_NEAR(p.tip_um.x, at(t).x, 0.5);
  EXPECT_NEAR(p.z_um, at(t).z, 0.5);
  EXPECT_NEAR(p.opening_um, 800 - 200 * t, 0.5);
  EXPECT_NEAR(p.velocity_um_s.x, 600, 5);
  EXPECT_NEAR(p.velocity_um_s.z, -300, 5);
  EXPECT_EQ(path.path().size(), 31u);
}

TEST(GripperPath, OneJawLostStillPlacesTheTipByTheOtherAndTheLastOpening) {
  GripperPathEstimator path;
  const auto [plus, minus] = jaws({0, 0}, 0, 500);
  path.update(0, plus, minus);
  auto [plus2, minus2] = jaws({0, 0}, 0, 500);
  minus2.tracked = false;
  minus2.um = {1e6, 1e6};  // whatever a lost target holds, it is not used
  const GripperEstimate e = path.update(1.0 / 30, plus2, minus2);
  EXPECT_TRUE(e.tracked);
  EXPECT_EQ(e.jaws_seen, 1);
  EXPECT_NEAR(e.tip_um.x, 0, 1e-9);
  EXPECT_NEAR(e.tip_um.y, 0, 1e-9);
  // Neither jaw: a prediction, not a measurement.
  plus2.tracked = false;
  const GripperEstimate none = path.update(2.0 / 30, plus2, minus2);
  EXPECT_FALSE(none.tracked);
  EXPECT_NEAR(none.tip_um.y, 0, 1e-9);
}

TEST(GripperPath, TheDirectionIsFilteredAcrossTheHalfTurn) {
  GripperPathEstimator path;
  for (int i = 0; i < 10; ++i) {
    const double a = 175 + 2 * i;  // 175 ... 193, reported as -167 past 180
    auto [plus, minus] = jaws({0, 0}, a, 500);
    plus.angle_deg = minus.angle_deg = a > 180 ? a - 360 : a;
    const GripperEstimate e = path.update(i / 30.0, plus, minus);
    EXPECT_NEAR(std::remainder(e.angle_deg - a, 360.0), 0, 0.5) << i;
    EXPECT_NEAR(e.opening_um, 500, 1) << i;
  }
}

TEST(GripperPath, TheCornersTurnTheJawsAndAJawsStrayAngleIsOutweighedOrOutvoted) {
  // The -y jaw's match turned 2.5 degrees beside a part's leads: the corners, exact, weigh four jaws.
  {
    GripperPathEstimator path;
    auto [plus, minus] = jaws({0, 0}, 12, 960);
    minus.angle_deg = 9.5;
    EXPECT_NEAR(path.update(0, plus, minus).angle_deg, 12 - 2.5 / 6, 1e-9);
  }
  // A corner is wrong (the -y jaw placed 100 um along its length): the line across disagrees with both
  // jaws by more than 3 degrees, and the median of the three, a jaw's own angle, is the direction.
  {
    GripperPathEstimator path;
    auto [plus, minus] = jaws({0, 0}, 12, 960);
    minus.um += cv::Point2d(std::cos(12 * CV_PI / 180), -std::sin(12 * CV_PI / 180)) * 100;
    plus.angle_deg = 12.4, minus.angle_deg = 11.8;
    EXPECT_NEAR(path.update(0, plus, minus).angle_deg, 11.8, 1e-9);
  }
}

TEST(GripperPath, TimeRunningBackwardsOrBadGainsAreRefused) {
  GripperPathEstimator path;
  const auto [plus, minus] = jaws({0, 0}, 0, 500);
  path.update(1.0, plus, minus);
  EXPECT_THROW(path.update(0.5, plus, minus), InputError);
  GripperPathOptions o;
  o.alpha = 0;
  EXPECT_THROW(GripperPathEstimator{o}, InputError);
}

}  // namespace
}  // namespace multiscope::track
