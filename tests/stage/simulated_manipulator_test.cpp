#include "multiscope/stage/simulated_manipulator.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

namespace multiscope::stage {
namespace {

template <class T>
bool is_ready(std::future<T>& f) {
  return f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

template <class T>
T run_until_ready(SimulatedManipulator& m, std::future<T>& f, double max_s = 20) {
  for (double t = 0; !is_ready(f) && t < max_s; t += 0.01) m.advance(0.01);
  EXPECT_TRUE(is_ready(f));
  return f.get();
}

JawRequest jaws_to(double width_um, double speed_um_s = 0) {
  JawRequest r;
  r.width_um = width_um;
  r.speed_um_s = speed_um_s;
  return r;
}

TEST(SimulatedManipulator, ArmMovesLikeAStageAndIsDoneOnlyWhenSettled) {
  SimulatedManipulator m;
  MoveRequest r;
  r.target = {300, -200, 1500};
  auto f = m.move_to(r);
  m.advance(0.1);
  EXPECT_TRUE(m.moving());
  EXPECT_FALSE(is_ready(f));
  const MoveResult done = run_until_ready(m, f);
  EXPECT_EQ(done.status, MoveStatus::done) << done.reason;
  EXPECT_FALSE(m.moving());
  EXPECT_NEAR(m.position().z_um, 1500, 0.0051);
  // 1.54 mm at 1 mm/s, no faster.
  EXPECT_GT(done.duration_s, std::sqrt(300 * 300 + 200 * 200 + 1500 * 1500) / 1000);
}

TEST(SimulatedManipulator, OutsideItsTravelOrTooFastIsRefusedWithAReason) {
  SimulatedManipulator m;
  MoveRequest r;
  r.target = {0, 0, 3500};
  MoveResult out = m.move_to(r).get();
  EXPECT_EQ(out.status, MoveStatus::refused);
  EXPECT_NE(out.reason.find("z target 3500"), std::string::npos) << out.reason;
  r.target = {0, 0, 100};
  r.speed_um_s = 5000;
  out = m.move_to(r).get();
  EXPECT_EQ(out.status, MoveStatus::refused);
  EXPECT_NE(out.reason.find("above the limit"), std::string::npos) << out.reason;
}

TEST(SimulatedManipulator, JawsReachTheirWidthAtTheirSpeed) {
  SimulatedManipulator m;
  auto f = m.set_jaws(jaws_to(200, 400));
  m.advance(0.5);
  EXPECT_TRUE(m.jaws_moving());
  EXPECT_NEAR(m.jaw_width_um(), 600 - 0.5 * 400, 1e-6);
  const JawResult r = run_until_ready(m, f);
  EXPECT_EQ(r.status, MoveStatus::done) << r.reason;
  EXPECT_FALSE(r.blocked);
  EXPECT_DOUBLE_EQ(r.width_um, 200);
  EXPECT_NEAR(r.duration_s, 1.0, 0.002);
}

TEST(SimulatedManipulator, ClosingOnAPartStopsAtItsWidthAndSaysBlocked) {
  SimulatedManipulator m;
  // A 240 um wide part between the jaws where the arm is above z 100, none elsewhere.
  m.set_contact([](const StagePosition& p) { return p.z_um < 100 ? 240.0 : 0.0; });
  auto grip = m.set_jaws(jaws_to(100));
  const JawResult r = run_until_ready(m, grip);
  EXPECT_EQ(r.status, MoveStatus::done) << r.reason;
  EXPECT_TRUE(r.blocked);
  EXPECT_DOUBLE_EQ(r.width_um, 240);
  // Lifted clear (nothing between the jaws now), the same closing is a miss: the jaws close fully.
  auto open = m.set_jaws(jaws_to(600));
  run_until_ready(m, open);
  MoveRequest up;
  up.target = {0, 0, 500};
  auto lift = m.move_to(up);
  run_until_ready(m, lift);
  auto miss = m.set_jaws(jaws_to(100));
  const JawResult missed = run_until_ready(m, miss);
  EXPECT_FALSE(missed.blocked);
  EXPECT_DOUBLE_EQ(missed.width_um, 100);
}

TEST(SimulatedManipulator, StopHaltsArmAndJawsAndABadJawCommandIsRefused) {
  SimulatedManipulator m;
  MoveRequest r;
  r.target = {1000, 0, 0};
  auto arm = m.move_to(r);
  auto jaws = m.set_jaws(jaws_to(0, 100));
  m.advance(0.2);
  m.stop("operator pressed stop");
  ASSERT_TRUE(is_ready(arm));
  ASSERT_TRUE(is_ready(jaws));
  EXPECT_EQ(arm.get().status, MoveStatus::stopped);
  const JawResult j = jaws.get();
  EXPECT_EQ(j.status, MoveStatus::stopped);
  EXPECT_EQ(j.reason, "operator pressed stop");
  const double w = m.jaw_width_um();
  m.advance(0.5);
  EXPECT_DOUBLE_EQ(m.jaw_width_um(), w);

  const JawResult wide = m.set_jaws(jaws_to(1200)).get();
  EXPECT_EQ(wide.status, MoveStatus::refused);
  EXPECT_NE(wide.reason.find("jaw width 1200 um is outside [0, 1000] um"), std::string::npos) << wide.reason;
  EXPECT_EQ(m.set_jaws(jaws_to(std::nan(""))).get().status, MoveStatus::refused);
  EXPECT_EQ(m.set_jaws(jaws_to(100, 9000)).get().status, MoveStatus::refused);
}

TEST(SimulatedManipulator, ANewJawCommandSupersedesTheLast) {
  SimulatedManipulator m;
  auto first = m.set_jaws(jaws_to(0, 100));
  m.advance(0.1);
  auto second = m.set_jaws(jaws_to(600));
  ASSERT_TRUE(is_ready(first));
  EXPECT_EQ(first.get().status, MoveStatus::stopped);
  EXPECT_DOUBLE_EQ(run_until_ready(m, second).width_um, 600);
}

WristRequest wrist_to(double angle_deg, double speed_deg_s = 0) {
  WristRequest r;
  r.angle_deg = angle_deg;
  r.speed_deg_s = speed_deg_s;
  return r;
}

TEST(SimulatedManipulator, TheWristTurnsAtItsSpeedAndABadTurnIsRefused) {
  SimulatedManipulator m;
  auto f = m.turn_wrist(wrist_to(-45, 30));
  m.advance(0.5);
  EXPECT_TRUE(m.wrist_moving());
  EXPECT_NEAR(m.wrist_angle_deg(), -15, 1e-9);
  const WristResult r = run_until_ready(m, f);
  EXPECT_EQ(r.status, MoveStatus::done) << r.reason;
  EXPECT_DOUBLE_EQ(r.angle_deg, -45);
  EXPECT_NEAR(r.duration_s, 1.5, 0.002);

  const WristResult far = m.turn_wrist(wrist_to(270)).get();
  EXPECT_EQ(far.status, MoveStatus::refused);
  EXPECT_NE(far.reason.find("wrist angle 270 deg is outside [-200, 200] deg"), std::string::npos) << far.reason;
  const WristResult fast = m.turn_wrist(wrist_to(10, 500)).get();
  EXPECT_NE(fast.reason.find("above the limit 90 deg/s"), std::string::npos) << fast.reason;
  EXPECT_EQ(m.turn_wrist(wrist_to(std::nan(""))).get().status, MoveStatus::refused);
  EXPECT_DOUBLE_EQ(m.wrist_angle_deg(), -45);  // nothing refused moved it
}

TEST(SimulatedManipulator, StopHaltsTheWristAndANewTurnSupersedesTheLast) {
  SimulatedManipulator m;
  auto first = m.turn_wrist(wrist_to(90, 45));
  m.advance(0.2);
  auto second = m.turn_wrist(wrist_to(-30, 45));
  ASSERT_TRUE(is_ready(first));
  EXPECT_EQ(first.get().status, MoveStatus::stopped);
  m.advance(0.2);
  m.stop("dead-man released");
  ASSERT_TRUE(is_ready(second));
  const WristResult s = second.get();
  EXPECT_EQ(s.status, MoveStatus::stopped);
  EXPECT_EQ(s.reason, "dead-man released");
  EXPECT_NEAR(s.angle_deg, 0, 1e-9);  // +9 deg, then back 9 deg at 45 deg/s
  m.advance(1.0);
  EXPECT_NEAR(m.wrist_angle_deg(), 0, 1e-9);
}

}  // namespace
}  // namespace multiscope::stage
