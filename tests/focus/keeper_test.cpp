// Keeping a target in focus while it moves: the keeper's step on a known
// curve whose peak drifts, and the whole loop on the simulator with a part
// lifted and carried sideways while the tracker follows it.
#include <gtest/gtest.h>

#include <cmath>

#include "focus_rig.h"
#include "multiscope/common/error.h"
#include "multiscope/focus/autofocus.h"
#include "multiscope/focus/focus_keeper.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/track/teach.h"

namespace multiscope::focus {
namespace {

using testing::FocusRig;

TEST(FocusKeeper, FollowsAPeakThatDriftsOnAGaussianCurve) {
  KeepFocusOptions o;
  FocusKeeper k(300, o);
  double peak = 300, z = 300;
  for (int frame = 0; frame < 150; ++frame) {
    const double t = frame * o.frame_interval_s;
    peak = 300 + (frame < 100 ? 60.0 * t : 200);  // 60 um/s, then still
    const double s = 1000 * std::exp(-(z - peak) * (z - peak) / (2 * o.width_um * o.width_um));
    z = k.update(t, z, s);
    if ((frame > 40 && frame < 100) || frame > 130) {
      EXPECT_LE(std::abs(k.focus_z_um() - peak), 2.0) << frame;
    }
    EXPECT_LE(std::abs(z - k.focus_z_um()), o.dither_um + 60 * o.frame_interval_s + 1e-9);
  }
}

TEST(FocusKeeper, BadOptionsAreInputErrors) {
  KeepFocusOptions o;
  o.dither_um = 0;
  EXPECT_THROW(FocusKeeper(0, o), InputError);
  o = {};
  o.width_um = -1;
  EXPECT_THROW(FocusKeeper(0, o), InputError);
  EXPECT_THROW(FocusKeeper(NAN, {}), InputError);
}

// The IC's models, taught from the part alone at the plate's origin, stage at z 0.
track::TargetModel teach_ic(const sim::MicroscopeSimulator& s) {
  sim::PlacedPart alone = s.scene().parts[0];
  alone.x_um = alone.y_um = alone.angle_deg = alone.z_um = 0;
  FocusRig teach(s.with_objects({alone}, std::nullopt), 0.0);
  const sim::PartSpec& spec = alone.spec;
  const cv::RotatedRect region({0, 0},
                               cv::Size2f(float(spec.length_um), float(spec.width_um + 2 * spec.lead_length_um)), 0);
  return track::teach_target("IC", teach.cameras.capture().filtered, s.true_views(), region,
                             {spec.length_um, spec.width_um});
}

TEST(KeepInFocus, APartLiftedAndCarriedStaysInFocus) {
  sim::Scene sc = sim::default_scene(6);
  sc.parts[0].angle_deg = 10;
  const sim::MicroscopeSimulator base(sim::optics_preset("realistic"), sc);
  // From `moving_from_s` on the stage's clock, the part rises at 80 um/s
  // and moves +x at 60 um/s, for 3 s (a gripper lifting and carrying it).
  double moving_from_s = INFINITY;
  const stage::SimulatedStage* clock = nullptr;
  auto lifted_um = [&](double t) { return 80.0 * std::clamp(t - moving_from_s, 0.0, 3.0); };
  auto carried_um = [&](double t) { return 60.0 * std::clamp(t - moving_from_s, 0.0, 3.0); };
  FocusRig w(
      [&] {
        sim::PlacedPart p = sc.parts[0];
        const double t = clock ? clock->clock_s() : 0;
        p.z_um = lifted_um(t), p.x_um += carried_um(t);
        return base.with_objects({p}, std::nullopt);
      },
      250.0, FocusRig::travel(0));
  clock = &w.stage;

  track::MultiViewTracker tracker(base.true_views());
  const int target = tracker.add_target(teach_ic(base));
  const track::TrackFrame f = tracker.update(w.cameras.capture().filtered, 0);
  ASSERT_TRUE(f.targets[0].tracked);
  const track::TargetState& st = f.targets[0];
  const AutofocusResult af = autofocus(w.io, target_regions(tracker.views(), st.um, st.angle_deg, st.size_um));
  ASSERT_TRUE(af.succeeded) << af.reason;
  ASSERT_NEAR(af.z_um, 300, 5);

  moving_from_s = w.stage.clock_s();
  // While it rises (after a second to learn the rate) and once it has
  // stopped (after 0.8 s to unlearn it), the estimate within 10 um of where
  // the top is in focus; the stop itself, a step of the rate, overshoots.
  double worst_moving = 0, worst_still = 0, worst_frame = 0;
  int moving = 0, still = 0;
  const KeepFocusResult r = keep_in_focus(w.io, tracker, target, 170, {}, [&](const KeptFrame& k) {
    const double t = w.stage.clock_s() - moving_from_s, truth = 300 + lifted_um(w.stage.clock_s());
    const double e = std::abs(k.focus_z_um - truth);
    if (t > 1.0 && t < 3.0) worst_moving = std::max(worst_moving, e), ++moving;
    if (t > 3.8) worst_still = std::max(worst_still, e), ++still;
    if (t > 1.0) worst_frame = std::max(worst_frame, std::abs(k.z_um - truth));
  });
  EXPECT_EQ(r.frames, 170) << r.reason;
  EXPECT_GT(moving, 50);
  EXPECT_GT(still, 20);
  EXPECT_LE(worst_moving, 10.0);
  EXPECT_LE(worst_still, 10.0);
  EXPECT_LE(worst_frame, 62.5);  // a quarter of the depth of field: blurred by at most 0.5 px
  std::printf(
      "[ figures  ] keep in focus, part rising 80 um/s and carried 60 um/s: estimate within %.2f um while "
      "rising, %.2f um once still; frames within %.1f um of focus (dither 20 um)\n",
      worst_moving, worst_still, worst_frame);
}

}  // namespace
}  // namespace multiscope::focus
