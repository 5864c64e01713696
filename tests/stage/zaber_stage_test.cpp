// The Zaber ASCII driver against the emulated device chain: rejection
// reasons, a fault flag (with its alert) failing the move, the default axes,
// microsteps, and a device that is not on the chain.
#include "device_stage_fixture.h"
#include "multiscope/common/error.h"

namespace multiscope::testing {
namespace {

using stage::MoveStatus;
using ZaberStageTest = DeviceStageTest;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST_P(ZaberStageTest, ARejectionIsRefusedWithItsReason) {
  stage::DeviceStage& s = open();
  emulator_->control("reject DRIVERDISABLED");
  auto f = s.move_to(to(100, 0));
  const stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::refused);
  EXPECT_TRUE(contains(r.reason, "rejected 'move abs 21000': DRIVERDISABLED (the driver is disabled")) << r.reason;
  EXPECT_TRUE(contains(r.reason, "x (zaber device 1 axis 1)")) << r.reason;
}

TEST_P(ZaberStageTest, AFaultFlagFailsTheMoveWithItsMeaning) {
  stage::DeviceStage& s = open();
  emulator_->control("fault FS");
  auto f = s.move_to(to(-1000, 0));
  const stage::MoveResult r = get(f);
  EXPECT_EQ(r.status, MoveStatus::stopped);
  EXPECT_TRUE(contains(r.reason, "fault FS (stalled and stopped)")) << r.reason;
  EXPECT_GT(emulated_um()[0], -1000);  // it stalled half-way
  f = s.move_to(to(-1000, 0));         // a new move clears the stall
  EXPECT_EQ(get(f).status, MoveStatus::done);
}

TEST_P(ZaberStageTest, MicrostepsConvertWithTheStepSizeAndTheOrigin) {
  stage::DeviceStage& s = open();
  auto f = s.move_to(to(123.4, -56.7, 8.9));
  ASSERT_EQ(get(f).status, MoveStatus::done);
  const auto st = emulator_->status();
  EXPECT_EQ(st["axes"][0]["position"].get<long long>(), 21234);  // (123.4 + 2000) / 0.1
  EXPECT_EQ(st["axes"][1]["position"].get<long long>(), 19433);
  EXPECT_EQ(st["axes"][2]["position"].get<long long>(), 89);
  EXPECT_NEAR(s.position().x_um, 123.4, 1e-6);
}

TEST_P(ZaberStageTest, TheDefaultAxesAreOneTwoAxisController) {
  uri_ = start_emulator({"--referenced"});
  const std::string uri = uri_.substr(0, uri_.find('?')) + "?um_per_step=0.1&origin_um=2000,2000";
  stage_ = stage::open_device_stage(stage::parse_stage_uri(uri), {});
  EXPECT_EQ(stage_->info().axes[0], "1:1");
  EXPECT_EQ(stage_->info().axes[1], "1:2");
  EXPECT_EQ(stage_->info().axes[2], "");
  auto f = stage_->move_to(to(50, 60));
  EXPECT_EQ(get(f).status, MoveStatus::done);
}

TEST_P(ZaberStageTest, ADeviceNotOnTheChainIsATimeoutNamingIt) {
  uri_ = start_emulator({"--referenced"});
  const std::string uri = uri_.substr(0, uri_.find('?')) + "?um_per_step=0.1&axes=1:1,4:1&timeout_s=0.5";
  try {
    stage::open_device_stage(stage::parse_stage_uri(uri), {});
    ADD_FAILURE() << "no error";
  } catch (const RuntimeFailure& e) {
    EXPECT_TRUE(contains(e.what(), "no reply to '/4 0")) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Zaber, ZaberStageTest, ::testing::Values(Rig{"zaber", "pty"}, Rig{"zaber", "tcp"}), rig_name);

}  // namespace
}  // namespace multiscope::testing
