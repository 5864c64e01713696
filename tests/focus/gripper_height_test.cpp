// The gripper's height from focus: autofocus on the manipulator's z, on the
// jaws' tips, in the realistic rig's views; the mount height it gives
// against the simulator's.
#include "multiscope/focus/gripper_height.h"

#include <gtest/gtest.h>

#include <iostream>

#include "multiscope/common/error.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/gripping.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/sim/sim_camera.h"
#include "multiscope/stage/simulated_manipulator.h"
#include "multiscope/track/gripper_path.h"

namespace multiscope::focus {
namespace {

struct ArmRig {
  sim::MicroscopeSimulator sim{sim::optics_preset("realistic"), sim::Scene{}};
  sim::GrippingWorld world{sim::Scene{}};  // the mount: arm z 0 puts the jaws at world z -1000
  stage::SimulatedManipulator arm;
  camera::CameraSet cameras;
  FocusIO io;

  explicit ArmRig(double start_arm_z_um)
      : arm(stage::SimulatedManipulator::default_travel(), {}, {}, {0, 0, start_arm_z_um}),
        cameras(rig::open_rig_cameras(rig::rig_preset("realistic"), sim::camera_sources(
                                                                        [this] {
                                                                          const sim::Gripper g = world.gripper_at(
                                                                              arm.position(), 0, arm.jaw_width_um());
                                                                          return sim.with_objects({}, g);
                                                                        },
                                                                        [] {
                                                                          return stage::StagePosition{0, 0, 600};
                                                                        }))) {
    io.cameras = &cameras;
    io.stage = &arm;
    io.wait = [this](double dt) { arm.advance(dt); };
  }
  // The +y jaw's last 600 um and 80 um of plate either side of it, in every view.
  std::vector<std::optional<Region>> jaw_tip_regions() const {
    const sim::Gripper g = world.gripper_at(arm.position(), 0, arm.jaw_width_um());
    const cv::Point2d c = cv::Point2d(g.x_um - 300, g.y_um) + track::jaw_normal(0) * (g.opening_um / 2 + 60);
    return target_regions(sim.true_views(), c, 0, {600, 260}, 1.0);
  }
};

TEST(GripperHeight, FocusOnTheArmsZGivesTheMountHeight) {
  // The realistic rig's plate is in focus at stage z 0: the high zoom's focal plane is at world z 0, where the
  // jaws are with the arm at z 1000. The stage is at z 600, the plate 600 um below that plane, out of the
  // jaws' way (the plate stops jaws driven into it). The arm starts 300 below to 500 um above the focus.
  for (const double start_um : {700.0, 1350.0, 1500.0}) {
    ArmRig r(start_um);
    FocusIO arm_io = arm_focus_io(r.io, r.arm);
    const GripperHeight h = gripper_height_from_focus(arm_io, r.jaw_tip_regions(), 0.0);
    ASSERT_TRUE(h.succeeded) << h.reason;
    std::cout << "[ figures  ] gripper height from arm z " << start_um << ": mount z " << h.z_origin_um
              << " um (true -1000), " << h.focus.frames << " frames\n";
    EXPECT_NEAR(h.z_origin_um, -1000, 5.0) << start_um;  // autofocus's own goal (docs/focus.md)
    EXPECT_NEAR(r.arm.position().z_um, h.focus.z_um, 0.01);
    EXPECT_NEAR(jaw_height_above_plate_um(h.z_origin_um, 550, 600), 150, 5.0);
  }
}

TEST(GripperHeight, APlateFocusThatIsNotANumberIsRefused) {
  ArmRig r(1200);
  FocusIO arm_io = arm_focus_io(r.io, r.arm);
  EXPECT_THROW(gripper_height_from_focus(arm_io, r.jaw_tip_regions(), NAN), InputError);
}

}  // namespace
}  // namespace multiscope::focus
