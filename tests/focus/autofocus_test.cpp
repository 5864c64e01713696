// Autofocus on the simulated stage's z with the realistic rig's cameras:
// accuracy and frames from random starts, from the rig's home within its own
// travel, on a target found by the tracker; a peak beyond the travel and a
// target without contrast are reported, not guessed; bad options refused.
#include "multiscope/focus/autofocus.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "focus_rig.h"
#include "multiscope/common/error.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/track/teach.h"

namespace multiscope::focus {
namespace {

using testing::FocusRig;
using testing::in_focus_z_um;

// One IC at plate (120, -60), turned 20 degrees.
sim::MicroscopeSimulator one_ic(uint64_t seed = 3) {
  sim::Scene s = sim::default_scene(seed);
  s.parts[0].x_um = 120, s.parts[0].y_um = -60, s.parts[0].angle_deg = 20;
  return sim::MicroscopeSimulator(sim::optics_preset("realistic"), s);
}

// The IC's top in every view, from the truth (the tracker's pose is tested below).
std::vector<std::optional<Region>> top_regions(const sim::MicroscopeSimulator& s) {
  const sim::PlacedPart& p = s.scene().parts[0];
  return target_regions(s.true_views(), {p.x_um, p.y_um}, p.angle_deg, {p.spec.length_um, p.spec.width_um});
}

TEST(Autofocus, FromRandomStartsWithin500umTheIcTopIsFoundWithin5umIn20Frames) {
  const sim::MicroscopeSimulator s = one_ic();
  const double truth = in_focus_z_um(s, 0, "top", 2);
  ASSERT_NEAR(truth, 300, 1e-9);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> start(truth - 500, truth + 500);
  double worst = 0, worst_time = 0;
  int most_frames = 0;
  for (int run = 0; run < 16; ++run) {
    const double z0 = run == 0 ? truth - 500 : run == 1 ? truth + 500 : start(rng);
    FocusRig w(s, z0, -1000, 1 + 1000 * uint64_t(run));  // room below the plate's focus for starts under 0
    const AutofocusResult r = autofocus(w.io, top_regions(s));
    ASSERT_TRUE(r.succeeded) << "start " << z0 << ": " << r.reason;
    EXPECT_LE(std::abs(r.z_um - truth), 5.0)
        << "start " << z0 << " coarse " << r.coarse_z_um << " fine " << r.fine_z_um;
    EXPECT_LE(r.frames, 20) << "start " << z0;
    EXPECT_NEAR(w.stage.position().z_um, r.z_um, 0.05);  // the stage is left in focus
    worst = std::max(worst, std::abs(r.z_um - truth));
    most_frames = std::max(most_frames, r.frames);
    worst_time = std::max(worst_time, r.time_s);
  }
  std::printf("[ figures  ] autofocus, 16 starts within +-500 um: worst error %.2f um, at most %d frames, %.2f s\n",
              worst, most_frames, worst_time);
}

TEST(Autofocus, FromTheRigsHomeWithinItsOwnTravel) {
  const sim::MicroscopeSimulator s = one_ic();
  FocusRig w(s, 0.0);  // the rig's travel: z from 0, the plate's focus
  const AutofocusResult r = autofocus(w.io, top_regions(s));
  ASSERT_TRUE(r.succeeded) << r.reason;
  EXPECT_LE(std::abs(r.z_um - 300), 5.0);
  for (const FocusSample& f : r.samples) EXPECT_GE(f.z_um, 0.0);  // never asked below the travel
  EXPECT_EQ(r.samples.back().z_um, r.z_um);
}

TEST(Autofocus, TheTargetIsWhereTheTrackerSeesIt) {
  const sim::MicroscopeSimulator s = one_ic(5);
  // Teach the IC alone at the plate's origin (stage at z 0, as the experiments do).
  sim::PlacedPart alone = s.scene().parts[0];
  alone.x_um = alone.y_um = alone.angle_deg = 0;
  FocusRig teach(s.with_objects({alone}, std::nullopt), 0.0);
  const std::vector<cv::Mat> frames = teach.cameras.capture().filtered;
  const sim::PartSpec& spec = alone.spec;
  const cv::RotatedRect region({0, 0},
                               cv::Size2f(float(spec.length_um), float(spec.width_um + 2 * spec.lead_length_um)), 0);
  const track::TargetModel model =
      track::teach_target("IC", frames, s.true_views(), region, {spec.length_um, spec.width_um});
  FocusRig w(s, 700.0, -1000);
  track::MultiViewTracker tracker(s.true_views());
  const int target = tracker.add_target(model);
  const track::TrackFrame f = tracker.update(w.cameras.capture().filtered, 0);
  ASSERT_TRUE(f.targets[0].tracked);
  const track::TargetState& st = f.targets[size_t(target)];
  const AutofocusResult r = autofocus(w.io, target_regions(tracker.views(), st.um, st.angle_deg, st.size_um));
  ASSERT_TRUE(r.succeeded) << r.reason;
  EXPECT_LE(std::abs(r.z_um - 300), 5.0);
}

TEST(Autofocus, ALiftedPartIsFocusedAtItsOwnHeight) {
  sim::Scene sc = one_ic().scene();
  sc.parts[0].z_um = 450;  // held above the plate
  const sim::MicroscopeSimulator s(sim::optics_preset("realistic"), sc);
  FocusRig w(s, 500.0);
  const AutofocusResult r = autofocus(w.io, top_regions(s));
  ASSERT_TRUE(r.succeeded) << r.reason;
  EXPECT_LE(std::abs(r.z_um - 750), 5.0);
}

TEST(Autofocus, APeakBeyondTheTravelIsReportedNotGuessed) {
  const sim::MicroscopeSimulator s = one_ic();
  stage::StageTravel t = FocusRig::travel(0);
  t.z_max_um = 120;  // the IC's top (in focus at 300) is out of reach
  FocusRig w([s] { return s; }, 0.0, t);
  const AutofocusResult r = autofocus(w.io, top_regions(s));
  EXPECT_FALSE(r.succeeded);
  EXPECT_NE(r.reason.find("beyond"), std::string::npos) << r.reason;
  EXPECT_NEAR(r.z_um, 120, 0.05);  // left at the sharpest z it can reach
  for (const FocusSample& f : r.samples) EXPECT_LE(f.z_um, 120.0);
}

TEST(Autofocus, AFocusAtTheEndOfTheTravelIsSaidToBeThereOrBeyond) {
  // The plate's focus is the rig's z = 0, the end of its travel: its peak
  // cannot be bracketed, so the search cannot tell it from one beyond; it
  // says so and leaves the stage at the sharpest z it can reach.
  sim::Scene bare = sim::default_scene(4);
  bare.parts.clear();
  const sim::MicroscopeSimulator s(sim::optics_preset("realistic"), bare);
  FocusRig w(s, 350.0);
  const AutofocusResult r = autofocus(w.io, std::vector<std::optional<Region>>(3, Region{}));
  EXPECT_FALSE(r.succeeded);
  EXPECT_NE(r.reason.find("at or beyond"), std::string::npos) << r.reason;
  EXPECT_NEAR(r.z_um, 0, 0.05);
}

TEST(Autofocus, WithoutContrastThereIsNoPeakAndTheStageGoesBack) {
  sim::Scene flat;
  flat.plate.contrast_grey = 0;  // a blank plate: only noise, which does not defocus
  const sim::MicroscopeSimulator s(sim::optics_preset("realistic"), flat);
  FocusRig w(s, 200.0);
  const std::vector<std::optional<Region>> whole(3, Region{{200, 150, 240, 180}, {}});
  const AutofocusResult r = autofocus(w.io, whole);
  EXPECT_FALSE(r.succeeded);
  EXPECT_NE(r.reason.find("no focus peak"), std::string::npos) << r.reason;
  EXPECT_NEAR(w.stage.position().z_um, 200.0, 0.05);
}

TEST(Autofocus, BadOptionsAreInputErrors) {
  const sim::MicroscopeSimulator s = one_ic();
  FocusRig w(s, 0.0);
  const auto regions = top_regions(s);
  AutofocusOptions o;
  o.max_frames = 5;
  EXPECT_THROW(autofocus(w.io, regions, o), InputError);
  o = {};
  o.coarse_view = 3;
  EXPECT_THROW(autofocus(w.io, regions, o), InputError);
  o = {};
  o.fine_step_um = 0;
  EXPECT_THROW(autofocus(w.io, regions, o), InputError);
  std::vector<std::optional<Region>> unseen = regions;
  unseen[2].reset();
  EXPECT_THROW(autofocus(w.io, unseen, {}), InputError);
  EXPECT_THROW(autofocus(w.io, {regions[0]}, {}), InputError);
  FocusIO none;
  EXPECT_THROW(autofocus(none, regions, {}), InputError);
}

}  // namespace
}  // namespace multiscope::focus
