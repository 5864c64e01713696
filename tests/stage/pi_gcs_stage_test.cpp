// The PI GCS driver against the emulated controller: controller errors with
// PI's meaning (refused at once, or read with ERR? after the move), error 5
// telling to run home, axis mapping and units.
#include "device_stage_fixture.h"
#include "multiscope/common/error.h"

namespace multiscope::testing {
namespace {

using stage::MoveStatus;
using PiGcsStageTest = DeviceStageTest;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST_P(PiGcsStageTest, AControllerErrorRefusesTheMoveWithTheCodeAndItsMeaning) {
  stage::DeviceStage& s = open();
  emulator_->control("error 7");
  auto f = s.move_to(to(100, 0));
  const stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::refused);
  EXPECT_TRUE(contains(r.reason, "PI error 7 (Position out of limits)")) << r.reason;
  EXPECT_TRUE(contains(r.reason, "'MOV 1 0.100000")) << r.reason;
  EXPECT_FALSE(emulator_moving());
  f = s.move_to(to(100, 0));
  EXPECT_EQ(get(f).status, MoveStatus::done);  // the error was read and cleared
}

TEST_P(PiGcsStageTest, ErrorFiveSaysToRunHome) {
  stage::DeviceStage& s = open();
  emulator_->control("error 5");
  auto f = s.move_to(to(100, 0));
  const stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::refused);
  EXPECT_TRUE(contains(r.reason, "PI error 5 (Unallowable move attempted on unreferenced axis")) << r.reason;
  EXPECT_TRUE(contains(r.reason, "multiscope stage home")) << r.reason;
}

TEST_P(PiGcsStageTest, AnErrorAfterTheMoveIsReadWithErrAndFailsIt) {
  stage::DeviceStage& s = open();
  emulator_->control("late-error 216");
  auto f = s.move_to(to(-200, 100));
  const stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::stopped);
  EXPECT_TRUE(contains(r.reason, "PI error 216 (The connected stage has driven into a limit switch)")) << r.reason;
}

TEST_P(PiGcsStageTest, AxesMapToControllerAxesAndUnitsConvert) {
  // x is the controller's axis 2, y its axis 1; no z. Stage 0 is controller 0.1 mm on axis 2.
  stage::DeviceStage& s = open({"--referenced"}, "axes=2,1&origin_um=100,0");
  EXPECT_EQ(s.info().axes[0], "2");
  EXPECT_EQ(s.info().axes[2], "");
  EXPECT_DOUBLE_EQ(s.limits().z_min_um, 0);
  EXPECT_DOUBLE_EQ(s.limits().z_max_um, 0);
  EXPECT_NEAR(s.limits().x_min_um, -2100, 1e-6);
  auto f = s.move_to(to(400, -300));
  ASSERT_EQ(get(f).status, MoveStatus::done);
  const auto st = emulator_->status();
  EXPECT_NEAR(st["axes"][1]["position"].get<double>(), 0.5, 1e-6);   // controller axis 2 = x + 0.1 mm
  EXPECT_NEAR(st["axes"][0]["position"].get<double>(), -0.3, 1e-6);  // controller axis 1 = y
  f = s.move_to(to(0, 0, 50));
  EXPECT_EQ(get(f).status, MoveStatus::refused);  // z has no axis
}

TEST_P(PiGcsStageTest, AnAxisTheControllerDoesNotHaveIsBadInput) {
  const std::string uri = start_emulator({"--referenced"}, "axes=1,9");
  try {
    stage::open_device_stage(stage::parse_stage_uri(uri), {});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "no axis '9' (it has 1, 2, 3)")) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(PiGcs, PiGcsStageTest, ::testing::Values(Rig{"pi-gcs", "pty"}, Rig{"pi-gcs", "tcp"}),
                         rig_name);

}  // namespace
}  // namespace multiscope::testing
