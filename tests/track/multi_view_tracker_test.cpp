#include "multiscope/track/multi_view_tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/sim/truth.h"
#include "multiscope/track/teach.h"

namespace multiscope::track {
namespace {

sim::Scene two_ics() {
  sim::Scene s = sim::default_scene(3);
  s.parts.clear();
  sim::PlacedPart a, b;
  a.spec.seed = 11, a.x_um = -700, a.y_um = 300, a.angle_deg = 20;
  b.spec.seed = 12, b.x_um = 700, b.y_um = -300, b.angle_deg = -35;
  s.parts = {a, b};
  return s;
}

// The part's outline plus a margin, as a world-um rotated rectangle.
cv::RotatedRect part_region(const sim::PlacedPart& p, cv::Point2d stage_um, double margin_um = 0) {
  const double w = p.spec.width_um + 2 * p.spec.lead_length_um + 2 * margin_um;
  const double l = p.spec.length_um + 2 * margin_um;
  // RotatedRect turns clockwise on screen; the part's angle counter-clockwise.
  return cv::RotatedRect(cv::Point2f(float(p.x_um + stage_um.x), float(p.y_um + stage_um.y)),
                         cv::Size2f(float(l), float(w)), float(-p.angle_deg));
}

struct TrackScene {
  sim::MicroscopeSimulator sim;
  std::vector<geometry::ViewGeometry> views;
  std::vector<TargetModel> models;
  std::vector<filter::Pipeline> pipelines;  // the rig preset's, one per camera
  // The frames as the tracker sees them: through each camera's pipeline.
  std::vector<cv::Mat> frames(cv::Point2d stage, uint64_t i, const sim::MicroscopeSimulator* other = nullptr) {
    std::vector<cv::Mat> f = (other ? *other : sim).render(stage, i);
    for (size_t v = 0; v < f.size(); ++v) f[v] = pipelines[v].apply(f[v]);
    return f;
  }
  explicit TrackScene(const std::string& optics) : sim(sim::optics_preset(optics), two_ics()), views(sim.true_views()) {
    for (const auto& c : rig::rig_preset(optics).cameras) pipelines.push_back(filter::Pipeline::parse(c.pipeline));
    const auto frames = this->frames({0, 0}, 0);
    for (const auto& p : sim.scene().parts)
      models.push_back(teach_target("IC", frames, views, part_region(p, {0, 0}), {p.spec.length_um, p.spec.width_um}));
  }
};

// Tracks both ICs while the stage follows a sine; every view that fully sees
// a part must measure it within 0.1 px of the truth (the high zoom drops out
// and takes the part back as it leaves and re-enters the field: hand-off).
void track_sine(const std::string& optics, double tol_px, double tol_um) {
  TrackScene s(optics);
  MultiViewTracker tracker(s.views);
  for (auto& m : s.models) tracker.add_target(m);
  double worst_px = 0, worst_um = 0;
  std::string worst_at;
  int handoffs = 0, measured = 0;
  std::vector<bool> was_seen(s.views.size(), true);
  for (int i = 0; i < 120; ++i) {
    const double t = i / 30.0;
    const cv::Point2d stage(700 * std::sin(2 * CV_PI * t / 4.0), 150 * std::sin(2 * CV_PI * t / 3.0));
    const TrackFrame f = tracker.update(s.frames(stage, uint64_t(i + 1)), t);
    const sim::FrameTruth truth = s.sim.truth(stage, uint64_t(i + 1));
    for (size_t k = 0; k < 2; ++k) {
      const TargetState& st = f.targets[k];
      EXPECT_TRUE(st.tracked) << "frame " << i << " target " << k;
      worst_um = std::max(worst_um, cv::norm(st.um - truth.objects[k].world_um));
      for (size_t v = 0; v < s.views.size(); ++v) {
        const auto& vt = truth.objects[k].views[v];
        if (vt.visibility != sim::Visibility::full) continue;
        const ViewObservation& o = st.views[v];
        // Fully visible with the model's margin to spare: it must be found.
        if (!o.expected) continue;
        EXPECT_TRUE(o.found) << "frame " << i << " target " << k << " view " << v;
        if (!o.found) continue;
        ++measured;
        const double e = cv::norm(o.px - vt.center_px);
        if (e > worst_px)
          worst_px = e, worst_at = cv::format("frame %d target %zu view %zu score %.1f", i, k, v, o.score);
        if (k == 0 && v == 2 && !was_seen[v]) ++handoffs;
      }
      if (k == 0) was_seen[2] = st.views[2].found;
    }
  }
  std::cout << "[ figures  ] " << optics << ": worst view error " << worst_px << " px, worst fused error " << worst_um
            << " um (worst view at " << worst_at << ") over " << measured << " view measurements, " << handoffs
            << " hand-offs into the high zoom\n";
  EXPECT_LE(worst_px, tol_px);
  EXPECT_LE(worst_um, tol_um);
  EXPECT_GE(handoffs, 1);
}

TEST(Tracker, FollowsTwoPartsThroughASineOnThePaperRig) { track_sine("paper", 0.1, 0.5); }
TEST(Tracker, FollowsTwoPartsThroughASineOnTheRealisticRig) { track_sine("realistic", 0.25, 1.5); }

TEST(Tracker, LostPartIsReacquiredFromTheLowZoom) {
  // Both ICs are tracked: they look alike, so a lost target must not latch
  // onto the other one while it is away.
  TrackScene s("paper");
  MultiViewTracker tracker(s.views);
  for (auto& m : s.models) tracker.add_target(m);
  EXPECT_TRUE(tracker.update(s.sim.render({0, 0}, 1), 0.0).targets[0].tracked);
  // The part is taken away for a few frames, then put back elsewhere.
  const auto gone = s.sim.with_objects({s.sim.scene().parts[1]}, std::nullopt);
  for (int i = 0; i < 4; ++i) {
    const TrackFrame f = tracker.update(gone.render({0, 0}, 2 + i), (1 + i) / 30.0);
    EXPECT_FALSE(f.targets[0].tracked) << "frame " << i;
    EXPECT_TRUE(f.targets[1].tracked) << "frame " << i;
  }
  sim::PlacedPart moved = s.sim.scene().parts[0];
  moved.x_um = -300, moved.y_um = 400, moved.angle_deg = 32;
  const auto back = s.sim.with_objects({moved, s.sim.scene().parts[1]}, std::nullopt);
  const TrackFrame f = tracker.update(back.render({0, 0}, 9), 6 / 30.0);
  ASSERT_TRUE(f.targets[0].tracked);
  EXPECT_NEAR(f.targets[0].um.x, -300, 1.0);
  EXPECT_NEAR(f.targets[0].um.y, 400, 1.0);
  EXPECT_NEAR(match::wrap_deg(f.targets[0].angle_deg - 32), 0, 0.2);
  // Re-acquired in the low zoom and handed off to the others in the same frame.
  EXPECT_TRUE(f.targets[0].views[2].found);
  EXPECT_TRUE(f.targets[1].tracked);
  EXPECT_NEAR(f.targets[1].um.x, 700, 1.0);
}

TEST(Tracker, AViewWithoutAFrameIsNotSearchedAndTheOthersTrack) {
  // A camera that is down gives an empty frame: the targets are measured in
  // the other views, and acquired from the lowest zoom that has a frame.
  TrackScene s("paper");
  MultiViewTracker tracker(s.views);
  for (auto& m : s.models) tracker.add_target(m);
  const TrackFrame all = tracker.update(s.frames({0, 0}, 1), 0.0);
  ASSERT_TRUE(all.targets[0].tracked && all.targets[1].tracked);
  ASSERT_TRUE(all.targets[0].views[1].found) << "the test needs the IC in the middle zoom";
  for (int i = 0; i < 3; ++i) {
    std::vector<cv::Mat> frames = s.frames({0, 0}, uint64_t(2 + i));
    frames[0] = cv::Mat();  // the low zoom is down
    const TrackFrame f = tracker.update(frames, (1 + i) / 30.0);
    for (const TargetState& t : f.targets) {
      EXPECT_FALSE(t.views[0].expected || t.views[0].found) << t.name << " frame " << i;
      EXPECT_EQ(t.views[1].found, true) << t.name << " frame " << i;
      EXPECT_TRUE(t.tracked);
    }
    EXPECT_NEAR(f.targets[0].um.x, all.targets[0].um.x, 0.5);
    EXPECT_NEAR(f.targets[0].um.y, all.targets[0].um.y, 0.5);
  }
  // A new target, the low zoom down: acquired from the middle zoom.
  MultiViewTracker fresh(s.views);
  fresh.add_target(s.models[0]);
  std::vector<cv::Mat> frames = s.frames({0, 0}, 5);
  frames[0] = cv::Mat();
  const TrackFrame f = fresh.update(frames, 0.0);
  ASSERT_TRUE(f.targets[0].tracked);
  EXPECT_TRUE(f.targets[0].views[1].found);
  EXPECT_NEAR(f.targets[0].um.x, all.targets[0].um.x, 1.0);
  EXPECT_NEAR(f.targets[0].um.y, all.targets[0].um.y, 1.0);
  // Every view down: nothing searched, nothing thrown, the targets coast.
  const TrackFrame none = fresh.update(std::vector<cv::Mat>(s.views.size()), 1 / 30.0);
  EXPECT_FALSE(none.targets[0].tracked);
}

TEST(Tracker, FusionDropsAViewWithAFalseMatch) {
  TrackScene s("paper");
  MultiViewTracker tracker(s.views);
  tracker.add_target(s.models[0]);
  tracker.update(s.sim.render({0, 0}, 1), 0.0);
  // In the mid view, the part is shifted by 8 px (a false match within the
  // search window): the low and high views outvote it.
  std::vector<cv::Mat> frames = s.sim.render({0, 0}, 2);
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 8, 0, 1, 0);
  cv::warpAffine(frames[1].clone(), frames[1], shift, frames[1].size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
  const TrackFrame f = tracker.update(frames, 1 / 30.0);
  const TargetState& st = f.targets[0];
  ASSERT_TRUE(st.views[1].found);
  EXPECT_FALSE(st.views[1].used);
  EXPECT_TRUE(st.views[0].used);
  EXPECT_TRUE(st.views[2].used);
  const sim::FrameTruth truth = s.sim.truth({0, 0}, 2);
  EXPECT_LT(cv::norm(st.um - truth.objects[0].world_um), 0.5);
}

TEST(Tracker, DistancesBetweenPartsScaleWithZoom) {
  TrackScene s("paper");
  MultiViewTracker tracker(s.views);
  for (auto& m : s.models) tracker.add_target(m);
  const TrackFrame f = tracker.update(s.sim.render({0, 0}, 1), 0.0);
  ASSERT_EQ(f.distances.size(), 1u);
  const auto& d = f.distances[0];
  ASSERT_GT(d.px[0], 0);
  EXPECT_NEAR(d.px[1] / d.px[0], 1.5, 0.0005);
  EXPECT_NEAR(d.px[2] / d.px[0], 3.0, 0.001);
  EXPECT_NEAR(d.um, std::hypot(1400, 600), 0.5);
}

TEST(Tracker, AHintPicksOneOfTwoIdenticalParts) {
  // Two copies of the same IC: the operator points near the second one, and
  // it is the one acquired (at whatever angle), while an unhinted target
  // takes the other.
  TrackScene s("paper");
  sim::PlacedPart a = s.sim.scene().parts[0], b = a;
  b.x_um = 650, b.y_um = -350, b.angle_deg = -63;
  const auto twins = s.sim.with_objects({a, b}, std::nullopt);
  for (const cv::Point2d hint : {cv::Point2d(620, -330), cv::Point2d(-680, 320)}) {
    MultiViewTracker tracker(s.views);
    const int picked = tracker.add_target_near(s.models[0], hint, 400);
    const int other = tracker.add_target(s.models[0]);
    const TrackFrame f = tracker.update(twins.render({0, 0}, 1), 0.0);
    ASSERT_TRUE(f.targets[size_t(picked)].tracked);
    const sim::PlacedPart& want = hint.x > 0 ? b : a;
    const sim::PlacedPart& rest = hint.x > 0 ? a : b;
    EXPECT_NEAR(f.targets[size_t(picked)].um.x, want.x_um, 1.0);
    EXPECT_NEAR(f.targets[size_t(picked)].um.y, want.y_um, 1.0);
    EXPECT_NEAR(match::wrap_deg(f.targets[size_t(picked)].angle_deg - want.angle_deg), 0, 0.3);
    ASSERT_TRUE(f.targets[size_t(other)].tracked);
    EXPECT_NEAR(f.targets[size_t(other)].um.x, rest.x_um, 1.0);
  }
  // Nothing near the hint: not acquired, rather than taking a part elsewhere.
  MultiViewTracker tracker(s.views);
  const int lonely = tracker.add_target_near(s.models[0], {0, -2000}, 300);
  EXPECT_FALSE(tracker.update(twins.render({0, 0}, 2), 0.0).targets[size_t(lonely)].tracked);
  EXPECT_THROW(tracker.add_target_near(s.models[0], {0, 0}, 0), InputError);
}

TEST(Teach, ExcludedRegionsAreLeftOutOfTheMask) {
  TrackScene s("paper");
  const auto frames = s.frames({0, 0}, 0);
  const sim::PlacedPart& p = s.sim.scene().parts[0];
  const cv::RotatedRect whole = part_region(p, {0, 0});
  const cv::RotatedRect hole(whole.center, cv::Size2f(whole.size.width * 0.5f, whole.size.height * 0.5f), whole.angle);
  const TargetModel full = teach_target("IC", frames, s.views, whole, {p.spec.length_um, p.spec.width_um});
  const TargetModel holed = teach_target("IC", frames, s.views, whole, {p.spec.length_um, p.spec.width_um}, 12, {hole});
  for (size_t v = 0; v < s.views.size(); ++v) {
    ASSERT_TRUE(full.per_view[v] && holed.per_view[v]);
    const double n_full = cv::countNonZero(full.per_view[v]->mask()),
                 n_holed = cv::countNonZero(holed.per_view[v]->mask());
    // A quarter of the area is cut out.
    EXPECT_NEAR(n_holed / n_full, 0.75, 0.03) << v;
  }
}

// Every view zoomed about its centre by `zoom` (the zoom knob turned).
std::vector<cv::Mat> zoomed(const std::vector<cv::Mat>& frames, double zoom) {
  std::vector<cv::Mat> out;
  for (const cv::Mat& f : frames) {
    const cv::Mat m = cv::getRotationMatrix2D(cv::Point2f((f.cols - 1) / 2.f, (f.rows - 1) / 2.f), 0.0, zoom);
    cv::Mat z;
    cv::warpAffine(f, z, m, f.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    out.push_back(z);
  }
  return out;
}

// The zoom knob is turned by 5 % while a part near the centre is tracked:
// models made for 0.9..1.1 keep it in every view and report the scale; the
// same models without a scale range lose it in the views where 5 % moves
// the model's rim by pixels.
TEST(Tracker, ScaleModelsFollowAZoomThatIsTurned) {
  TrackScene s("paper");
  sim::PlacedPart p = s.sim.scene().parts[0];
  p.x_um = 40, p.y_um = -30, p.angle_deg = 15;
  const sim::MicroscopeSimulator one = s.sim.with_objects({p}, std::nullopt);
  const auto taught = s.frames({0, 0}, 0, &one);
  const cv::RotatedRect region = part_region(p, {0, 0});
  const cv::Size2d size{p.spec.length_um, p.spec.width_um};
  const TargetModel scaled = teach_target("IC", taught, s.views, region, size, 12, {}, {0.9, 1.1});
  const TargetModel plain = teach_target("IC", taught, s.views, region, size);
  for (const auto& m : scaled.per_view) {
    if (m) {
      EXPECT_DOUBLE_EQ(m->options().scales.max, 1.1);
    }
  }
  MultiViewTracker with_scale(s.views), without(s.views);
  with_scale.add_target(scaled, cv::Point2d(p.x_um, p.y_um), p.angle_deg);
  without.add_target(plain, cv::Point2d(p.x_um, p.y_um), p.angle_deg);
  int plain_views = 0, scale_views = 0;
  double worst = 0;
  for (int i = 0; i <= 30; ++i) {
    const double zoom = 1.0 + 0.05 * i / 30.0;
    const auto frames = zoomed(s.frames({0, 0}, uint64_t(i + 1), &one), zoom);
    const TargetState a = with_scale.update(frames, i / 30.0).targets[0];
    const TargetState b = without.update(frames, i / 30.0).targets[0];
    ASSERT_TRUE(a.tracked) << "frame " << i << " zoom " << zoom;
    EXPECT_NEAR(a.scale, zoom, 0.002 * zoom) << "frame " << i;
    worst = std::max(worst, std::abs(a.scale / zoom - 1));
    EXPECT_EQ(b.scale, 1.0);
    for (const ViewObservation& o : a.views) {
      if (!o.found) continue;
      EXPECT_NEAR(o.scale, zoom, 0.002 * zoom) << "frame " << i;
      if (i == 30) ++scale_views;
    }
    if (i == 30)
      for (const ViewObservation& o : b.views) plain_views += o.found ? 1 : 0;
  }
  std::cout << "[ figures  ] zoom turned by 5 %: scale error at most " << 100 * worst << " %; at 1.05, " << scale_views
            << " views found with scale models, " << plain_views << " without\n";
  EXPECT_EQ(scale_views, 3);
  EXPECT_LT(plain_views, scale_views);
}

TEST(Tracker, BadInputIsAnError) {
  TrackScene s("paper");
  MultiViewTracker tracker(s.views);
  EXPECT_THROW(tracker.update({cv::Mat()}, 0), InputError);
  TargetModel wrong = s.models[0];
  wrong.per_view.pop_back();
  EXPECT_THROW(tracker.add_target(wrong), InputError);
  TargetModel narrow = s.models[0];
  narrow.per_view[0] =
      match::NccModel::create(cv::Mat(40, 40, CV_8UC1, cv::Scalar(0)) + cv::Mat::eye(40, 40, CV_8UC1) * 200);
  EXPECT_THROW(tracker.add_target(narrow), InputError);
  TargetModel strict = s.models[0];
  strict.min_score = 120;
  EXPECT_THROW(tracker.add_target(strict), InputError);
  EXPECT_THROW(MultiViewTracker({}), InputError);
  tracker.add_target(s.models[0]);
  EXPECT_THROW(tracker.replace_model(1, s.models[0]), InputError);
  EXPECT_THROW(tracker.replace_model(0, wrong), InputError);
  EXPECT_THROW(tracker.replace_model(0, narrow), InputError);
  EXPECT_THROW(tracker.hint(1, {0, 0}, 100), InputError);
  EXPECT_THROW(tracker.hint(0, {NAN, 0}, 100), InputError);
  EXPECT_THROW(tracker.hint(0, {0, 0}, 0), InputError);
}

TEST(Tracker, AReacquiredTargetIsTakenBackOnlyWhereAndAtTheAngleItsHintSays) {
  // Two copies of the same IC; the target follows a, and is told it follows the wrong one.
  TrackScene s("paper");
  sim::PlacedPart a = s.sim.scene().parts[0], b = a;
  b.x_um = 650, b.y_um = -350, b.angle_deg = -63;
  const auto twins = s.sim.with_objects({a, b}, std::nullopt);
  MultiViewTracker tracker(s.views);
  tracker.add_target(s.models[0]);
  TrackFrame f = tracker.update(twins.render({0, 0}, 1), 0.0);
  ASSERT_TRUE(f.targets[0].tracked);
  ASSERT_NEAR(f.targets[0].um.x, a.x_um, 1.0);
  // At b's place but a quarter turn off its angle: nothing there matches, and a is not taken instead.
  tracker.reacquire(0, {b.x_um, b.y_um}, 200, b.angle_deg + 90);
  for (int i = 0; i < 2; ++i)
    EXPECT_FALSE(tracker.update(twins.render({0, 0}, 2 + i), (1 + i) / 30.0).targets[0].tracked);
  // At b's own angle, it is taken back at b.
  tracker.reacquire(0, {b.x_um, b.y_um}, 200, b.angle_deg);
  f = tracker.update(twins.render({0, 0}, 4), 3 / 30.0);
  ASSERT_TRUE(f.targets[0].tracked);
  EXPECT_NEAR(f.targets[0].um.x, b.x_um, 1.0);
  EXPECT_NEAR(f.targets[0].um.y, b.y_um, 1.0);
  EXPECT_NEAR(match::wrap_deg(f.targets[0].angle_deg - b.angle_deg), 0, 0.3);
  // Held where it is (the part does not move): hidden and shown again, it comes back at b, not at a.
  tracker.hint_where_it_is(0, 100);
  const auto only_a = s.sim.with_objects({a}, std::nullopt);
  for (int i = 0; i < 4; ++i)
    EXPECT_FALSE(tracker.update(only_a.render({0, 0}, 5 + i), (4 + i) / 30.0).targets[0].tracked) << "frame " << i;
  f = tracker.update(twins.render({0, 0}, 9), 8 / 30.0);
  ASSERT_TRUE(f.targets[0].tracked);
  EXPECT_NEAR(f.targets[0].um.x, b.x_um, 1.0);
  EXPECT_NEAR(f.targets[0].um.y, b.y_um, 1.0);
}

TEST(Tracker, AReplacedModelSearchesTheTargetWhereItIsFromTheNextFrame) {
  TrackScene s("paper");
  MultiViewTracker tracker(s.views);
  tracker.add_target(s.models[0]);
  ASSERT_TRUE(tracker.update(s.sim.render({0, 0}, 1), 0.0).targets[0].tracked);
  // The same part taught again elsewhere on the plate (the stage moved): the target goes on where it was.
  const cv::Point2d moved(150, -100);
  const auto frames = s.frames(moved, 2);
  const sim::PlacedPart& a = s.sim.scene().parts[0];
  tracker.replace_model(
      0, teach_target("IC again", frames, s.views, part_region(a, moved), {a.spec.length_um, a.spec.width_um}));
  TrackFrame f = tracker.update(s.sim.render({0, 0}, 3), 1 / 30.0);
  ASSERT_TRUE(f.targets[0].tracked);
  EXPECT_EQ(f.targets[0].name, "IC");
  EXPECT_NEAR(f.targets[0].um.x, a.x_um, 0.5);
  EXPECT_NEAR(f.targets[0].um.y, a.y_um, 0.5);
  // The other IC's model matches this one worse in every view that sees it: the swap took effect.
  const TrackFrame before = f;
  tracker.replace_model(0, s.models[1]);
  f = tracker.update(s.sim.render({0, 0}, 4), 2 / 30.0);
  for (size_t v = 0; v < f.targets[0].views.size(); ++v) {
    if (!before.targets[0].views[v].found) continue;
    EXPECT_LT(f.targets[0].views[v].score, before.targets[0].views[v].score - 5) << "view " << v;
  }
}

}  // namespace
}  // namespace multiscope::track
