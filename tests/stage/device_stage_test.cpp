// Both drivers (PI GCS, Zaber ASCII) on both transports (the emulator's pty,
// its TCP port), through the Stage interface: travel, settling, refusals,
// supersession, stop, and every injected fault giving a clear error.
#include <cmath>
#include <iostream>
#include <thread>

#include "device_stage_fixture.h"
#include "multiscope/common/error.h"

namespace multiscope::testing {
namespace {

using stage::MoveStatus;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST_P(DeviceStageTest, ConnectsAndKeepsToTheControllersTravelWithinTheRigs) {
  stage::DeviceStage& s = open();
  EXPECT_EQ(s.info().driver, protocol());
  EXPECT_FALSE(s.info().id.empty());
  // The emulated controllers travel +-2 mm in x and y and 0..4 mm in z; the
  // paper rig +-2.5 mm and 0..5 mm: the stage keeps to the smaller.
  const stage::StageTravel& t = s.limits();
  EXPECT_NEAR(t.x_min_um, -2000, 1e-6);
  EXPECT_NEAR(t.x_max_um, 2000, 1e-6);
  EXPECT_NEAR(t.y_max_um, 2000, 1e-6);
  EXPECT_NEAR(t.z_max_um, 4000, 1e-6);
  EXPECT_DOUBLE_EQ(t.max_speed_um_s, 1000);
  const auto at = emulated_um();
  const stage::StagePosition p = s.read_position();
  EXPECT_NEAR(p.x_um, at[0], 0.01);
  EXPECT_NEAR(p.y_um, at[1], 0.01);
}

TEST_P(DeviceStageTest, AMoveIsDoneOnlyWhenTheControllerHasSettledOnTheTarget) {
  stage::DeviceStage& s = open();
  const auto at0 = emulated_um();
  const auto t0 = std::chrono::steady_clock::now();
  auto f = s.move_to(to(-150.5, 320.25, 40));
  EXPECT_TRUE(s.moving());
  const stage::MoveResult r = get(f);
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.status, MoveStatus::done) << r.reason;
  // Done means the controller had settled: the emulator says so too.
  const auto st = emulator_->status();
  EXPECT_TRUE(st.at("settled").get<bool>()) << st.dump();
  const auto at = emulated_um();
  EXPECT_NEAR(at[0], -150.5, 0.1);
  EXPECT_NEAR(at[1], 320.25, 0.1);
  EXPECT_NEAR(at[2], 40, 0.1);
  EXPECT_NEAR(r.position.x_um, -150.5, 0.1);
  EXPECT_NEAR(s.position().y_um, 320.25, 0.1);
  // Each axis runs at 1000 um/s: the longest, y, travels 520.25 um (0.52 s), then settles for 20 ms.
  std::cout << "[ figures  ] " << protocol() << " over " << GetParam().transport << ": move from (" << at0[0] << ", "
            << at0[1] << ", 0) to (-150.5, 320.25, 40) um at 1000 um/s per axis: "
            << "move_to() to done " << took_s << " s (driver's duration " << r.duration_s << " s)\n";
}

TEST_P(DeviceStageTest, ATargetOutsideTheTravelIsRefusedAndNeverSent) {
  stage::DeviceStage& s = open();
  // 2200 um is inside the rig's travel but outside the controller's.
  auto f = s.move_to(to(2200, 0));
  ASSERT_TRUE(ready(f));
  const stage::MoveResult r = f.get();
  EXPECT_EQ(r.status, MoveStatus::refused);
  EXPECT_TRUE(contains(r.reason, "outside the travel")) << r.reason;
  f = s.move_to(to(0, 0, 0, 5000));
  EXPECT_EQ(get(f).status, MoveStatus::refused);  // above the speed limit
  EXPECT_THROW(s.set_velocity(1500), InputError);
  // The emulator counts commands outside its travel (TearDown asserts none).
}

TEST_P(DeviceStageTest, AnUnreferencedStageSaysToRunHomeAndHomeReferencesIt) {
  stage::DeviceStage& s = open({});  // as after power-up
  auto f = s.move_to(to(100, 100));
  stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::refused);
  EXPECT_TRUE(contains(r.reason, "home")) << r.reason;
  f = s.home();
  r = get(f);
  ASSERT_EQ(r.status, MoveStatus::done) << r.reason;
  f = s.move_to(to(100, 100));
  r = get(f);
  EXPECT_EQ(r.status, MoveStatus::done) << r.reason;
  EXPECT_NEAR(emulated_um()[0], 100, 0.1);
}

TEST_P(DeviceStageTest, ANewMoveSupersedesTheRunningOne) {
  stage::DeviceStage& s = open();
  auto first = s.move_to(to(-1800, 0));  // ~2 s at 1 mm/s
  std::this_thread::sleep_for(100ms);
  auto second = s.move_to(to(250, -250));
  const stage::MoveResult a = get(first);
  EXPECT_EQ(a.status, MoveStatus::stopped);
  EXPECT_TRUE(contains(a.reason, "superseded")) << a.reason;
  const stage::MoveResult b = get(second);
  ASSERT_EQ(b.status, MoveStatus::done) << b.reason;
  EXPECT_NEAR(emulated_um()[0], 250, 0.1);
  EXPECT_NEAR(emulated_um()[1], -250, 0.1);
}

TEST_P(DeviceStageTest, StopEndsTheMoveAndTheMotion) {
  stage::DeviceStage& s = open();
  auto f = s.move_to(to(-1800, 0));
  for (int i = 0; i < 1000 && s.position().x_um > 0; ++i) std::this_thread::sleep_for(5ms);
  s.stop("enough");
  const stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::stopped);
  EXPECT_TRUE(contains(r.reason, "enough")) << r.reason;
  std::this_thread::sleep_for(100ms);
  EXPECT_FALSE(emulator_moving());
  EXPECT_GT(emulated_um()[0], -1800);
  // PI: the stop's error 10 was read and cleared.
  if (protocol() == "pi-gcs") {
    EXPECT_EQ(emulator_->status().at("error").get<int>(), 0);
  }
  // And the stage moves again.
  f = s.move_to(to(10, 10));
  EXPECT_EQ(get(f).status, MoveStatus::done);
}

TEST_P(DeviceStageTest, AControllerThatDoesNotAnswerIsATimeoutNamingTheCommand) {
  stage::DeviceStage& s = open({"--referenced"}, "timeout_s=0.5");
  emulator_->control("no-reply on");
  try {
    s.read_position();
    ADD_FAILURE() << "no error";
  } catch (const RuntimeFailure& e) {
    EXPECT_TRUE(contains(e.what(), "no reply to '")) << e.what();
    EXPECT_TRUE(contains(e.what(), protocol() == "pi-gcs" ? "POS?" : "get pos")) << e.what();
  }
  auto f = s.move_to(to(100, 0));
  const stage::MoveResult r = get(f);
  EXPECT_NE(r.status, MoveStatus::done);
  EXPECT_TRUE(contains(r.reason, "no reply")) << r.reason;
  emulator_->control("no-reply off");
  EXPECT_NO_THROW(s.read_position());  // it recovers
}

TEST_P(DeviceStageTest, AGarbledReplyIsAnErrorAndTheDriverResynchronises) {
  // The protocol layer alone (no poller to meet the junk first).
  const std::string uri = start_emulator();
  auto c = stage::make_controller(stage::parse_stage_uri(uri));
  c->connect();
  emulator_->control("garbage 1");
  try {
    c->position();
    ADD_FAILURE() << "no error";
  } catch (const stage::GarbledReply& e) {
    EXPECT_TRUE(contains(e.what(), "garbled")) << e.what();
    EXPECT_TRUE(contains(e.what(), protocol() == "pi-gcs" ? "POS?" : "get pos")) << e.what();
  }
  for (int i = 0; i < 5; ++i) EXPECT_NO_THROW(c->position());
  c.reset();
  // Through the stage: junk in the middle of a move is retried, and the move completes.
  stage_ = stage::open_device_stage(stage::parse_stage_uri(uri), stage::StageTravel{});
  auto f = stage_->move_to(to(-300, 60));
  std::this_thread::sleep_for(50ms);
  emulator_->control("garbage 3");
  const stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::done) << r.reason;
  EXPECT_NEAR(emulated_um()[0], -300, 0.1);
}

TEST_P(DeviceStageTest, BusyForeverTimesOutNamingTheCommandAndStops) {
  stage::DeviceStage& s = open({"--referenced"}, "margin_s=1");
  emulator_->control("busy-forever");
  auto f = s.move_to(to(120, 0));
  const stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::timed_out);
  EXPECT_TRUE(contains(r.reason, "did not settle")) << r.reason;
  EXPECT_TRUE(contains(r.reason, protocol() == "pi-gcs" ? "MOV" : "move abs")) << r.reason;
  EXPECT_FALSE(emulator_moving());
}

TEST_P(DeviceStageTest, ASlowSettleIsWaitedForAndATooSlowOneTimesOut) {
  stage::DeviceStage& s = open({"--referenced"}, "margin_s=3");
  emulator_->control("slow-settle 1");
  auto f = s.move_to(to(80, 80));
  stage::MoveResult r = get(f);
  ASSERT_EQ(r.status, MoveStatus::done) << r.reason;
  EXPECT_GE(r.duration_s, 1.0);  // not before the settle ended
  EXPECT_TRUE(emulator_->status().at("settled").get<bool>());
  emulator_->control("slow-settle 30");
  f = s.move_to(to(0, 80));
  r = get(f);
  EXPECT_EQ(r.status, MoveStatus::timed_out);
  EXPECT_TRUE(contains(r.reason, "did not settle")) << r.reason;
}

TEST_P(DeviceStageTest, ADisconnectMidMoveReconnectsAndTheMoveCompletes) {
  stage::DeviceStage& s = open();
  emulator_->control("disconnect-mid-move");
  auto f = s.move_to(to(-900, 0));
  const stage::MoveResult r = get(f);
  ASSERT_EQ(r.status, MoveStatus::done) << r.reason;
  EXPECT_NEAR(emulated_um()[0], -900, 0.1);
  const auto st = emulator_->status();
  // The connection did drop (a new pty behind the link for the serial line), so
  // the move's end was read over a new connection.
  EXPECT_EQ(st.at("disconnects").get<long>(), 1);
  if (GetParam().transport == "tcp") {
    EXPECT_GE(emulator_->status().at("connections").get<long>(), 2);
  }
  EXPECT_NO_THROW(s.read_position());
}

TEST_P(DeviceStageTest, AControllerThatGoesAwayMidMoveEndsTheMoveWithTheConnectionsError) {
  stage::DeviceStage& s = open({"--referenced"}, "margin_s=1");
  auto f = s.move_to(to(-1500, 0));
  std::this_thread::sleep_for(200ms);
  emulator_.reset();  // the controller is gone (and does not come back)
  const stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::timed_out);
  EXPECT_TRUE(contains(r.reason, "did not settle")) << r.reason;
  EXPECT_TRUE(contains(r.reason, "last error: ")) << r.reason;
  EXPECT_TRUE(contains(r.reason, GetParam().transport == "tcp" ? "tcp://127.0.0.1" : "serial://")) << r.reason;
  EXPECT_THROW(s.read_position(), RuntimeFailure);
}

TEST_P(DeviceStageTest, TwoThreadsOnOnePortNeverMixUpReplies) {
  stage::DeviceStage& s = open();
  auto f = s.move_to(to(-500, 500));
  std::atomic<int> failures{0};
  std::string failure;
  std::mutex mu;
  std::vector<std::thread> readers;
  for (int t = 0; t < 2; ++t)
    readers.emplace_back([&] {
      for (int i = 0; i < 40; ++i) try {
          const stage::StagePosition p = s.read_position();
          if (!(p.x_um >= -2000 && p.x_um <= 2000)) ++failures;
        } catch (const std::exception& e) {
          ++failures;
          std::lock_guard<std::mutex> lock(mu);
          failure = e.what();
        }
    });
  for (auto& t : readers) t.join();
  EXPECT_EQ(failures.load(), 0) << failure;
  EXPECT_EQ(get(f).status, MoveStatus::done);
}

INSTANTIATE_TEST_SUITE_P(Drivers, DeviceStageTest,
                         ::testing::Values(Rig{"pi-gcs", "pty"}, Rig{"pi-gcs", "tcp"}, Rig{"zaber", "pty"},
                                           Rig{"zaber", "tcp"}),
                         rig_name);

}  // namespace
}  // namespace multiscope::testing
