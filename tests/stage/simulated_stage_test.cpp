#include "multiscope/stage/simulated_stage.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::stage {
namespace {

bool is_ready(std::future<MoveResult>& f) { return f.wait_for(std::chrono::seconds(0)) == std::future_status::ready; }

MoveRequest to(double x, double y, double speed = 0, double timeout = 30) {
  MoveRequest r;
  r.target = {x, y, 0};
  r.speed_um_s = speed;
  r.timeout_s = timeout;
  return r;
}

TEST(SimulatedStage, MoveCompletesOnlyWhenSettledAtTheTarget) {
  SimulatedStage s;
  auto f = s.move_to(to(1000, -400));
  double t = 0;
  while (!is_ready(f) && t < 10) {
    EXPECT_TRUE(s.moving());
    s.advance(0.01);
    t += 0.01;
  }
  ASSERT_TRUE(is_ready(f));
  const MoveResult r = f.get();
  EXPECT_EQ(r.status, MoveStatus::done) << r.reason;
  EXPECT_FALSE(s.moving());
  EXPECT_NEAR(s.position().x_um, 1000, 0.0051);
  EXPECT_NEAR(s.position().y_um, -400, 0.0051);
  // 1077 um at 1 mm/s, plus speeding up and braking (v / a = 0.2 s in all)
  // and the piezo's settling (under 0.1 s).
  const double travel_s = std::hypot(1000, 400) / 1000;
  EXPECT_GT(r.duration_s, travel_s);
  EXPECT_LT(r.duration_s, travel_s + 1000 / StageDynamics().accel_um_s2 + 0.1);
}

TEST(SimulatedStage, NeverExceedsTheSpeedLimit) {
  SimulatedStage s;
  auto f = s.move_to(to(2000, 0));
  double last = s.position().x_um;
  for (int i = 0; i < 3000 && !is_ready(f); ++i) {
    s.advance(0.001);
    const double x = s.position().x_um;
    EXPECT_LE((x - last) / 0.001, 1000 + 1e-6);
    last = x;
  }
}

TEST(SimulatedStage, OutsideTravelOrTooFastIsRefusedWithAReason) {
  SimulatedStage s;
  MoveResult r = s.move_to(to(2600, 0)).get();
  EXPECT_EQ(r.status, MoveStatus::refused);
  EXPECT_NE(r.reason.find("x target 2600"), std::string::npos) << r.reason;
  r = s.move_to(to(0, 0, 1500)).get();
  EXPECT_EQ(r.status, MoveStatus::refused);
  EXPECT_NE(r.reason.find("above the limit"), std::string::npos) << r.reason;
  r = s.move_to(to(std::nan(""), 0)).get();
  EXPECT_EQ(r.status, MoveStatus::refused);
  EXPECT_FALSE(s.moving());
  EXPECT_THROW(s.set_velocity(2000), InputError);
  EXPECT_THROW(s.set_velocity(0), InputError);
}

TEST(SimulatedStage, RelativeMoveOutsideTravelIsRefused) {
  SimulatedStage s({}, {}, {2400, 0, 0});
  const MoveResult r = s.move_by(200, 0).get();
  EXPECT_EQ(r.status, MoveStatus::refused);
  EXPECT_DOUBLE_EQ(s.position().x_um, 2400);
}

TEST(SimulatedStage, StopEndsTheMoveWhereTheStageIs) {
  SimulatedStage s;
  auto f = s.move_to(to(1500, 0));
  s.advance(0.5);
  s.stop("operator");
  ASSERT_TRUE(is_ready(f));
  const MoveResult r = f.get();
  EXPECT_EQ(r.status, MoveStatus::stopped);
  EXPECT_EQ(r.reason, "operator");
  const double x = s.position().x_um;
  EXPECT_GT(x, 300);
  EXPECT_LT(x, 600);
  s.advance(1.0);
  EXPECT_DOUBLE_EQ(s.position().x_um, x);  // no drift after a stop
}

TEST(SimulatedStage, TimeoutStopsAndReports) {
  SimulatedStage s;
  auto f = s.move_to(to(2000, 0, 100, 1.0));  // needs 20 s at 100 um/s
  s.advance(1.5);
  ASSERT_TRUE(is_ready(f));
  const MoveResult r = f.get();
  EXPECT_EQ(r.status, MoveStatus::timed_out);
  EXPECT_FALSE(s.moving());
}

TEST(SimulatedStage, NewMoveSupersedesTheOld) {
  SimulatedStage s;
  auto a = s.move_to(to(1000, 0));
  s.advance(0.1);
  auto b = s.move_to(to(-100, 0));
  ASSERT_TRUE(is_ready(a));
  EXPECT_EQ(a.get().status, MoveStatus::stopped);
  s.advance(3);
  ASSERT_TRUE(is_ready(b));
  EXPECT_EQ(b.get().status, MoveStatus::done);
  EXPECT_NEAR(s.position().x_um, -100, 0.0051);
}

TEST(SimulatedStage, HomeGoesToTheOrigin) {
  SimulatedStage s({}, {}, {-800, 300, 0});
  auto f = s.home();
  s.advance(3);
  ASSERT_TRUE(is_ready(f));
  EXPECT_EQ(f.get().status, MoveStatus::done);
  EXPECT_NEAR(s.position().x_um, 0, 0.0051);
  EXPECT_NEAR(s.position().y_um, 0, 0.0051);
}

}  // namespace
}  // namespace multiscope::stage
