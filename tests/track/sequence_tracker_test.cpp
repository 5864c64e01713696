// One target through a sequence (track::SequenceTracker): on footage made
// from real photographs (photo_sequence.h) the part is followed within the
// issue's bounds; on synthetic footage it turns without limit, is
// re-acquired after it was gone, and keeps within a bounded rotation.
#include "multiscope/track/sequence_tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"
#include "track/photo_sequence.h"

namespace multiscope::track {
namespace {

using testing::photo_sequence;

struct Accuracy {
  int frames = 0, within = 0, lost = 0, reacquired = 0;
  double rms_px = 0, max_px = 0, max_deg = 0;
};

SequenceTracker tracker_from_box(const cv::Mat& first, cv::Rect box, SequenceTrackerOptions o = {}) {
  match::ModelOptions mo;
  mo.angles = o.angles;
  const match::NccModel model = match::NccModel::create(first(box), {}, mo);
  return SequenceTracker(model, o, SequencePose{box.x + (box.width - 1) / 2.0, box.y + (box.height - 1) / 2.0, 0});
}

Accuracy run(const testing::PhotoSequence& q) {
  SequenceTracker t = tracker_from_box(q.frames[0], q.init_box);
  Accuracy a;
  double sum2 = 0;
  for (size_t i = 0; i < q.frames.size(); ++i) {
    const SequenceStep s = t.update(q.frames[i], double(i) / 30);
    ++a.frames;
    if (!s.found) {
      ++a.lost;
      continue;
    }
    a.reacquired += s.reacquired ? 1 : 0;
    const double e = std::hypot(s.x_px - q.truth[i].x, s.y_px - q.truth[i].y);
    const double ea = std::abs(match::wrap_deg(s.angle_deg - q.truth[i].z));
    sum2 += e * e;
    a.max_px = std::max(a.max_px, e), a.max_deg = std::max(a.max_deg, ea);
    a.within += (e <= 1.0 && ea <= 0.5) ? 1 : 0;
  }
  a.rms_px = std::sqrt(sum2 / std::max(1, a.frames - a.lost));
  return a;
}

// The bounds: >= 98 % of frames within 1 px and 0.5 deg, RMS <= 0.15 px, no frame lost.
TEST(SequenceTracker, FollowsATexturedPartOverRealPhotographs) {
  int sequences = 0;
  for (int k = 0; k < 3; ++k) {
    const auto q = photo_sequence(k);
    if (!q) continue;
    ++sequences;
    const Accuracy a = run(*q);
    std::cout << "[ figures  ] " << q->name << ": " << a.within << "/" << a.frames
              << " frames within 1 px and 0.5 deg, RMS " << a.rms_px << " px, worst " << a.max_px << " px / "
              << a.max_deg << " deg, lost " << a.lost << ", re-acquired " << a.reacquired << "\n";
    EXPECT_GE(a.within, int(std::ceil(0.98 * a.frames))) << q->name;
    EXPECT_LE(a.rms_px, 0.15) << q->name;
    EXPECT_EQ(a.lost, 0) << q->name;
  }
  if (sequences == 0)
    GTEST_SKIP() << "the photographs are absent: run `make testdata` (scripts/fetch-test-data.sh) or set "
                    "MULTISCOPE_TESTDATA";
}

// A textured disc turning two full turns while it moves: the angle is
// followed across +-180 without a jump in the tracker's own state.
TEST(SequenceTracker, FollowsRotationWithoutLimit) {
  const cv::Mat texture = image::random_texture({121, 121}, 5, 2.0);
  const cv::Size frame_size(320, 240);
  const cv::Rect box(120, 80, 81, 81);  // inside the disc of radius 60 at any turn
  cv::Mat disc_mask(texture.size(), CV_8U, cv::Scalar(0));
  cv::circle(disc_mask, {60, 60}, 58, cv::Scalar(255), -1);
  const cv::Mat ground = image::random_texture(frame_size, 9, 1.0, 90, 160);
  const auto frame = [&](double x, double y, double angle) {
    const cv::Mat part = image::place(texture, frame_size, 60, 60, x, y, angle);
    const cv::Mat m = image::place(disc_mask, frame_size, 60, 60, x, y, angle);
    cv::Mat out = ground.clone();
    part.copyTo(out, m > 128);
    return out;
  };
  std::optional<SequenceTracker> t;
  double worst_px = 0, worst_deg = 0;
  for (int i = 0; i < 180; ++i) {
    const double angle = 4.0 * i;  // 720 degrees: past +-180 four times
    const double x = 160 + 30 * std::sin(i * 0.05), y = 120 + 20 * std::sin(i * 0.04);
    const cv::Mat f = frame(x, y, angle);
    if (!t) t = tracker_from_box(f, box);
    const SequenceStep s = t->update(f, i / 30.0);
    ASSERT_TRUE(s.found) << "frame " << i;
    EXPECT_FALSE(s.reacquired) << "frame " << i << ": the window must keep it";
    worst_px = std::max(worst_px, std::hypot(s.x_px - x, s.y_px - y));
    worst_deg = std::max(worst_deg, std::abs(match::wrap_deg(s.angle_deg - angle)));
    EXPECT_GT(s.angle_deg, -180.0);
    EXPECT_LE(s.angle_deg, 180.0);
  }
  std::cout << "[ figures  ] two full turns: worst " << worst_px << " px, " << worst_deg << " deg\n";
  EXPECT_LE(worst_px, 0.25);
  EXPECT_LE(worst_deg, 0.25);
}

// The part leaves (five blank frames) and comes back somewhere else, turned:
// the lost frames are counted and the whole-frame search takes it again.
TEST(SequenceTracker, ReacquiresThePartAfterLosingIt) {
  const cv::Mat texture = image::random_texture({80, 60}, 3, 2.0);
  const cv::Mat ground = image::random_texture({320, 240}, 4, 6.0, 100, 140);
  const auto frame = [&](double x, double y, double angle) {
    cv::Mat out = ground.clone();
    const cv::Mat part = image::place(texture, out.size(), 39.5, 29.5, x, y, angle);
    const cv::Mat m =
        image::place(cv::Mat(texture.size(), CV_8U, cv::Scalar(255)), out.size(), 39.5, 29.5, x, y, angle);
    part.copyTo(out, m > 250);
    return out;
  };
  SequenceTracker t = tracker_from_box(frame(100.5, 100.5, 0), {65, 75, 72, 52});
  int i = 0;
  for (; i < 10; ++i) ASSERT_TRUE(t.update(frame(100.5 + i, 100.5, 0), i / 30.0).found);
  for (int k = 1; k <= 5; ++k, ++i) {
    const SequenceStep s = t.update(ground, i / 30.0);
    EXPECT_FALSE(s.found);
    EXPECT_EQ(s.lost_frames, k);
  }
  const SequenceStep back = t.update(frame(230.25, 150.75, -100), i / 30.0);
  ASSERT_TRUE(back.found);
  EXPECT_TRUE(back.reacquired);
  EXPECT_EQ(back.lost_frames, 0);
  EXPECT_NEAR(back.x_px, 230.25, 0.2);
  EXPECT_NEAR(back.y_px, 150.75, 0.2);
  EXPECT_NEAR(back.angle_deg, -100, 0.3);
  const SequenceStep next = t.update(frame(231.25, 150.75, -99), (i + 1) / 30.0);
  EXPECT_TRUE(next.found);
  EXPECT_FALSE(next.reacquired);
}

TEST(SequenceTracker, KeepsWithinABoundedRotation) {
  const cv::Mat texture = image::random_texture({80, 60}, 3, 2.0);
  const cv::Mat ground = image::random_texture({320, 240}, 4, 6.0, 100, 140);
  const auto frame = [&](double angle) {
    cv::Mat out = ground.clone();
    const cv::Mat part = image::place(texture, out.size(), 39.5, 29.5, 160.5, 120.5, angle);
    const cv::Mat m =
        image::place(cv::Mat(texture.size(), CV_8U, cv::Scalar(255)), out.size(), 39.5, 29.5, 160.5, 120.5, angle);
    part.copyTo(out, m > 250);
    return out;
  };
  SequenceTrackerOptions o;
  o.angles = {-20, 20};
  SequenceTracker t = tracker_from_box(frame(0), {125, 95, 72, 52}, o);
  for (int i = 0; i <= 15; ++i) {
    const SequenceStep s = t.update(frame(i), i / 30.0);
    ASSERT_TRUE(s.found) << i;
    EXPECT_NEAR(s.angle_deg, i, 0.3);
  }
  // Turned past the bound, it is reported at the bound or not at all, never beyond.
  for (int i = 16; i <= 40; ++i) {
    const SequenceStep s = t.update(frame(i), i / 30.0);
    if (s.found) {
      EXPECT_LE(s.angle_deg, 20.0 + 1e-9) << i;
    }
  }
  // A model made for fewer angles than the tracker is asked to follow.
  match::ModelOptions narrow;
  narrow.angles = {-5, 5};
  EXPECT_THROW(SequenceTracker(match::NccModel::create(texture, {}, narrow), o), InputError);
  o.window_px = 0;
  match::ModelOptions wide;
  wide.angles = {-20, 20};
  EXPECT_THROW(SequenceTracker(match::NccModel::create(texture, {}, wide), o), InputError);
}

}  // namespace
}  // namespace multiscope::track
