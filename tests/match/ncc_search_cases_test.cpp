// The matcher on masks, regions, several instances, periodic scenes, flat
// images and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <vector>

#include "brute_force.h"
#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"
#include "multiscope/match/ncc_search.h"
#include "search_scenes.h"

namespace multiscope::match {
namespace {

using testing::add_noise;
using testing::angle_error;
using testing::box_down;
using testing::brute_force_best;
using testing::ellipse_mask;
using testing::finite;
using testing::kFullCircle;
using testing::ncc_at;
using testing::paste;
using testing::paste_rotated;
using testing::score_of;

// Masked-out model pixels never count: garbage under them in the scene, or in
// the model image itself, changes neither the score nor the pose.
TEST(NccSearchMask, GarbageUnderTheMaskDoesNotCount) {
  const cv::Size ms(60, 52);
  const cv::Mat mask = ellipse_mask(ms, true);
  const cv::Mat model_img = image::random_texture(ms, 31, 2.0);
  cv::Mat model_garbage = model_img.clone();
  cv::Mat noise(ms, CV_8UC1);
  cv::randu(noise, 0, 256);
  noise.copyTo(model_garbage, 255 - mask);
  const NccModel m1 = NccModel::create(model_img, mask);
  const NccModel m2 = NccModel::create(model_garbage, mask);
  std::vector<Match> first;
  for (uint64_t g = 0; g < 4; ++g) {
    cv::Mat scene = image::random_texture({220, 200}, 40 + g, 2.0);
    paste(scene, model_img, mask, 90, 70);
    // Garbage under the masked-out pixels of the box.
    cv::Mat garbage(ms, CV_8UC1);
    cv::randu(garbage, 0, 256);
    if (g == 3) garbage.setTo(0);
    garbage.copyTo(scene(cv::Rect(90, 70, ms.width, ms.height)), 255 - mask);
    for (const NccModel* m : {&m1, &m2}) {
      const auto found = find_matches(*m, scene);
      EXPECT_EQ(found.size(), 1u) << "garbage " << g << (m == &m1 ? " clean model" : " model with garbage");
      if (found.empty()) continue;
      EXPECT_NEAR(found[0].score, 100.0, 1e-6) << g;
      EXPECT_NEAR(found[0].x, 90 + 29.5, 0.01) << g;
      EXPECT_NEAR(found[0].y, 70 + 25.5, 0.01) << g;
    }
  }
}

// Any non-zero mask value is a model pixel.
TEST(NccSearchMask, AnyNonZeroIsAModelPixel) {
  const cv::Size ms(48, 48);
  const cv::Mat mask255 = ellipse_mask(ms, false);
  cv::Mat mask1 = mask255 / 255;  // 0 / 1
  cv::Mat mask7 = mask1 * 7;
  const cv::Mat model_img = image::random_texture(ms, 32, 2.0);
  cv::Mat scene = image::random_texture({200, 200}, 33, 2.0);
  paste(scene, model_img, mask255, 61, 83);
  const auto ref = find_matches(NccModel::create(model_img, mask255), scene);
  ASSERT_EQ(ref.size(), 1u);
  for (const cv::Mat& m : {mask1, mask7}) {
    const auto found = find_matches(NccModel::create(model_img, m), scene);
    ASSERT_EQ(found.size(), 1u);
    EXPECT_DOUBLE_EQ(found[0].r, ref[0].r);
    EXPECT_DOUBLE_EQ(found[0].x, ref[0].x);
    EXPECT_DOUBLE_EQ(found[0].y, ref[0].y);
  }
}

// A masked model is found rotated too, with its garbage-filled box.
TEST(NccSearchMask, RotatedMaskedModelIsFound) {
  const int k = 4;
  const cv::Mat big = image::random_texture({800, 800}, 34, 2.5 * k);
  const cv::Mat base = box_down(big, k);
  const cv::Rect box(70, 74, 64, 56);
  const cv::Mat mask = ellipse_mask(box.size(), true);
  ModelOptions mo;
  mo.angles = kFullCircle;
  cv::Mat model_img = base(box).clone();
  cv::Mat garbage(box.size(), CV_8UC1);
  cv::randu(garbage, 0, 256);
  garbage.copyTo(model_img, 255 - mask);
  const NccModel model = NccModel::create(model_img, mask, mo);
  SearchOptions so;
  so.angles = kFullCircle;
  const double cx = box.x + 31.5, cy = box.y + 27.5;
  for (double a : {-140.7, 33.3, 95.0}) {
    const cv::Mat scene =
        box_down(image::place(big, big.size(), 4 * cx + 1.5, 4 * cy + 1.5, 4 * 99.4 + 1.5, 4 * 100.8 + 1.5, a), k);
    const auto found = find_matches(model, scene, so);
    ASSERT_EQ(found.size(), 1u) << a;
    EXPECT_LE(std::hypot(found[0].x - 99.4, found[0].y - 100.8), 0.1) << a;
    EXPECT_LE(angle_error(found[0].angle_deg, a), 0.05) << a << " found " << found[0].angle_deg;
    EXPECT_GT(found[0].score, 90) << a;
  }
}

// ---------------------------------------------------------------------------
// Regions.

// Image pixels outside the region still count: a region smaller than the
// model, around the copy's centre, finds it with score 100.
TEST(NccSearchRegion, ModelMayExtendBeyondTheRegion) {
  const cv::Mat img = image::random_texture({240, 200}, 50, 2.0);
  const cv::Rect box(90, 60, 64, 64);  // centre 121.5, 91.5: pixel (122, 92)
  const NccModel model = NccModel::create(img(box).clone());
  for (bool sub : {false, true}) {
    SearchOptions so;
    so.subpixel = sub;
    so.region = cv::Rect(122, 92, 1, 1);
    const auto found = find_matches(model, img, so);
    ASSERT_EQ(found.size(), 1u);
    EXPECT_NEAR(found[0].score, 100.0, 1e-6);
    EXPECT_NEAR(found[0].x, 121.5, 0.01);
    EXPECT_NEAR(found[0].y, 91.5, 0.01);
  }
}

// The region holds for the reported (sub-pixel) centre: the pixel containing
// it, floor(x + 0.5), must lie inside the rect, even when the best pose lies
// just outside (refinement must not carry the centre out of the region).
TEST(NccSearchRegion, ReportedCentrePixelLiesInTheRegion) {
  const cv::Mat img = image::random_texture({240, 200}, 51, 2.0);
  const cv::Rect box(90, 60, 64, 64);  // the copy's centre pixel is (122, 92)
  const NccModel model = NccModel::create(img(box).clone());
  for (const cv::Rect region : {cv::Rect(121, 92, 1, 1), cv::Rect(122, 91, 1, 1), cv::Rect(100, 70, 22, 22),
                                cv::Rect(123, 93, 30, 30), cv::Rect(110, 93, 30, 3)}) {
    for (bool sub : {false, true}) {
      SCOPED_TRACE(::testing::Message() << "region " << region << (sub ? " subpixel" : ""));
      SearchOptions so;
      so.subpixel = sub;
      so.region = region;
      so.min_score = 0;
      const auto found = find_matches(model, img, so);
      const auto bf = brute_force_best(img(box).clone(), {}, img, region);
      EXPECT_EQ(found.size(), 1u) << "brute-force best in region " << bf.x << "," << bf.y << " score "
                                  << score_of(bf.r);
      if (found.empty()) continue;
      const cv::Point p(int(std::floor(found[0].x + 0.5)), int(std::floor(found[0].y + 0.5)));
      EXPECT_TRUE(region.contains(p)) << "reported " << found[0].x << "," << found[0].y << " score " << found[0].score
                                      << "; brute-force best in region " << bf.x << "," << bf.y << " score "
                                      << score_of(bf.r);
    }
  }
}

// ---------------------------------------------------------------------------
// Several instances and overlap suppression.

TEST(NccSearchInstances, FindsEveryInstanceOnceWithItsPose) {
  cv::Mat scene = image::random_texture({320, 320}, 60, 2.5);
  const cv::Mat model_img = image::random_texture({48, 48}, 61, 2.5);
  struct Truth {
    double x, y, angle;
  };
  const std::vector<Truth> truth{
      {70, 70, 0}, {250.5, 72.25, 35}, {68.75, 251, -110}, {249.4, 248.6, 170.5}, {160.2, 159.7, -20.3}};
  for (const Truth& t : truth) paste_rotated(scene, model_img, t.x, t.y, t.angle);
  ModelOptions mo;
  mo.angles = kFullCircle;
  const NccModel model = NccModel::create(model_img, {}, mo);
  for (int extra : {0, 3}) {
    SCOPED_TRACE(::testing::Message() << "max_results " << truth.size() + extra);
    SearchOptions so;
    so.angles = kFullCircle;
    so.min_score = 70;
    so.max_results = int(truth.size()) + extra;
    const auto found = find_matches(model, scene, so);
    EXPECT_EQ(found.size(), truth.size());
    for (size_t i = 1; i < found.size(); ++i) EXPECT_GE(found[i - 1].score, found[i].score);  // best first
    for (const Truth& t : truth) {
      int hits = 0;
      for (const Match& m : found)
        if (std::hypot(m.x - t.x, m.y - t.y) <= 0.5 && angle_error(m.angle_deg, t.angle) <= 0.5) {
          ++hits;
          EXPECT_GT(m.score, 90.0);
        }
      EXPECT_EQ(hits, 1) << "instance at " << t.x << "," << t.y << " angle " << t.angle;
    }
  }
}

// Two exact copies whose 80x60 boxes overlap by 70% (the model's support is
// the box's left 24 columns, so both copies are intact): max_overlap 0.5
// keeps one, 0.9 keeps both.
TEST(NccSearchInstances, OverlapSuppressionFollowsMaxOverlap) {
  const cv::Size ms(80, 60);
  cv::Mat mask(ms, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 24, 60)).setTo(255);
  const cv::Mat model_img = image::random_texture(ms, 70, 2.0);
  cv::Mat scene = image::random_texture({260, 220}, 71, 2.0);
  paste(scene, model_img, mask, 60, 80);
  paste(scene, model_img, mask, 84, 80);  // box overlap (80 - 24) / 80 = 0.7
  const NccModel model = NccModel::create(model_img, mask);
  SearchOptions so;
  so.max_results = 5;
  so.min_score = 90;
  so.max_overlap = 0.5;
  auto one = find_matches(model, scene, so);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_NEAR(one[0].score, 100.0, 1e-6);
  EXPECT_NEAR(one[0].y, 80 + 29.5, 0.01);
  EXPECT_TRUE(std::abs(one[0].x - (60 + 39.5)) < 0.01 || std::abs(one[0].x - (84 + 39.5)) < 0.01) << one[0].x;
  so.max_overlap = 0.9;
  auto two = find_matches(model, scene, so);
  ASSERT_EQ(two.size(), 2u);
  std::vector<double> xs{two[0].x, two[1].x};
  std::sort(xs.begin(), xs.end());
  EXPECT_NEAR(xs[0], 60 + 39.5, 0.01);
  EXPECT_NEAR(xs[1], 84 + 39.5, 0.01);
  for (const Match& m : two) {
    EXPECT_NEAR(m.score, 100.0, 1e-6);
    EXPECT_NEAR(m.y, 80 + 29.5, 0.01);
  }
}

// ---------------------------------------------------------------------------
// Periodic scenes: many near-matches must not hide the global best.

// A 24x24 pattern tiled over the scene, each tile with its own grey-level
// noise (near-matches score about 90), and one clean window: the exact copy.
struct PeriodicScene {
  cv::Mat scene, model;
  double x, y;  // the copy's centre
};
PeriodicScene periodic_scene(uint64_t seed, cv::Size scene_size, cv::Size model_size, int copy_tile_x,
                             int copy_tile_y) {
  const int p = 24;
  const cv::Mat tile = image::random_texture({p, p}, seed, 2.0);
  cv::Mat clean(scene_size, CV_8UC1);
  for (int y = 0; y < clean.rows; ++y)
    for (int x = 0; x < clean.cols; ++x) clean.at<uchar>(y, x) = tile.at<uchar>(y % p, x % p);
  cv::Mat noisy = clean.clone();
  for (int ty = 0; ty * p < noisy.rows; ++ty)
    for (int tx = 0; tx * p < noisy.cols; ++tx) {
      const cv::Rect r = cv::Rect(tx * p, ty * p, p, p) & cv::Rect(0, 0, noisy.cols, noisy.rows);
      add_noise(clean(r), 14.0, seed * 1000 + ty * 100 + tx).copyTo(noisy(r));
    }
  const cv::Rect box(5 + p * copy_tile_x, 9 + p * copy_tile_y, model_size.width, model_size.height);
  PeriodicScene s;
  s.model = clean(box).clone();
  s.scene = noisy;
  s.model.copyTo(s.scene(box));
  s.x = box.x + (box.width - 1) / 2.0;
  s.y = box.y + (box.height - 1) / 2.0;
  return s;
}

TEST(NccSearchPeriodic, ExactCopyBeatsManyNearMatches) {
  int seen_near = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const PeriodicScene s = periodic_scene(seed, {320, 300}, {56, 56}, int(seed % 4) + 3, int(seed * 3 % 5) + 2);
    SCOPED_TRACE(::testing::Message() << "seed " << seed << " copy at " << s.x << "," << s.y);
    // How good the near-matches are (one period away from the copy, and far).
    const NccModel model = NccModel::create(s.model);
    const auto near = ncc_at(s.model, {}, s.scene, int(s.x - 27.5) - 24 * 2, int(s.y - 27.5));
    ASSERT_TRUE(near.has_value());
    if (score_of(*near) > 80) ++seen_near;
    for (bool sub : {false, true}) {
      SearchOptions so;
      so.subpixel = sub;
      const auto found = find_matches(model, s.scene, so);
      ASSERT_EQ(found.size(), 1u);
      EXPECT_NEAR(found[0].score, 100.0, 1e-6)
          << "near-match score " << score_of(*near) << "; found " << found[0].x << "," << found[0].y;
      EXPECT_NEAR(found[0].x, s.x, 0.01);
      EXPECT_NEAR(found[0].y, s.y, 0.01);
    }
  }
  EXPECT_GE(seen_near, 4);  // the scene really is a trap
}

TEST(NccSearchPeriodic, ExactCopyBeatsNearMatchesWithRotation) {
  ModelOptions mo;
  mo.angles = kFullCircle;
  SearchOptions so;
  so.angles = kFullCircle;
  for (uint64_t seed = 11; seed <= 13; ++seed) {
    const PeriodicScene s = periodic_scene(seed, {300, 280}, {56, 56}, int(seed % 4) + 3, int(seed % 3) + 3);
    SCOPED_TRACE(::testing::Message() << "seed " << seed << " copy at " << s.x << "," << s.y);
    const NccModel model = NccModel::create(s.model, {}, mo);
    const auto found = find_matches(model, s.scene, so);
    ASSERT_EQ(found.size(), 1u);
    EXPECT_NEAR(found[0].score, 100.0, 1e-4)
        << "found " << found[0].x << "," << found[0].y << " angle " << found[0].angle_deg;
    EXPECT_NEAR(found[0].x, s.x, 0.01);
    EXPECT_NEAR(found[0].y, s.y, 0.01);
    EXPECT_LE(angle_error(found[0].angle_deg, 0.0), 0.01);
  }
}

// ---------------------------------------------------------------------------
// Flat images and bad input.

// A flat image region scores 0, never NaN or infinity.
TEST(NccSearchFlat, FlatRegionScoresZero) {
  cv::Mat scene = image::random_texture({220, 220}, 80, 2.0);
  scene(cv::Rect(40, 40, 150, 150)).setTo(128);
  const NccModel model = NccModel::create(image::random_texture({32, 32}, 81, 2.0));
  for (bool sub : {false, true}) {
    SearchOptions so;
    so.subpixel = sub;
    so.min_score = 0;
    so.max_results = 4;
    so.region = cv::Rect(80, 80, 60, 60);  // every placement lies inside the flat square
    const auto found = find_matches(model, scene, so);
    for (const Match& m : found) {
      EXPECT_TRUE(finite(m));
      EXPECT_EQ(m.score, 0.0);
      EXPECT_EQ(m.r, 0.0);
    }
  }
}

TEST(NccSearchFlat, FlatImageGivesNoMatch) {
  const cv::Mat flat(200, 180, CV_8UC1, cv::Scalar(77));
  ModelOptions mo;
  mo.angles = kFullCircle;
  const NccModel model = NccModel::create(image::random_texture({40, 36}, 82, 2.0), {}, mo);
  SearchOptions so;
  so.angles = kFullCircle;
  EXPECT_TRUE(find_matches(model, flat, so).empty());
  so.min_score = 0;
  so.max_results = 3;
  for (const Match& m : find_matches(model, flat, so)) {
    EXPECT_TRUE(finite(m));
    EXPECT_EQ(m.score, 0.0);
  }
}

// No instance: nothing passes a high minimum score.
TEST(NccSearch, NoInstanceNoMatch) {
  const NccModel model = NccModel::create(image::random_texture({48, 48}, 83, 2.0));
  const auto found = find_matches(model, image::random_texture({240, 200}, 84, 2.0));
  EXPECT_TRUE(found.empty()) << found[0].score;
}

// Grey conversion applies to the image too: a BGR copy finds the same match.
TEST(NccSearch, ColourImageIsConvertedToGrey) {
  const cv::Mat img = image::random_texture({200, 180}, 85, 2.0);
  const NccModel model = NccModel::create(img(cv::Rect(70, 50, 40, 40)).clone());
  cv::Mat bgr;
  cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  const auto found = find_matches(model, bgr);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].score, 100.0, 1e-6);
  EXPECT_NEAR(found[0].x, 89.5, 0.01);
}

TEST(NccSearchInput, ModelLargerThanImageThrows) {
  const NccModel model = NccModel::create(image::random_texture({64, 48}, 90, 2.0));
  EXPECT_THROW(find_matches(model, image::random_texture({63, 200}, 91, 2.0)), InputError);
  EXPECT_THROW(find_matches(model, image::random_texture({200, 47}, 92, 2.0)), InputError);
  EXPECT_THROW(find_matches(model, cv::Mat()), InputError);
  // Exactly the model's size is fine.
  EXPECT_NO_THROW(find_matches(model, image::random_texture({64, 48}, 93, 2.0)));
}

TEST(NccSearchInput, BadOptionsThrow) {
  const cv::Mat img = image::random_texture({200, 200}, 94, 2.0);
  ModelOptions mo;
  mo.angles = {-10, 10};
  const NccModel model = NccModel::create(img(cv::Rect(60, 60, 48, 48)).clone(), {}, mo);
  auto bad = [&](auto edit, const char* what) {
    SearchOptions so;
    edit(so);
    EXPECT_THROW(find_matches(model, img, so), InputError) << what;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  bad([](SearchOptions& s) { s.min_score = -0.1; }, "min_score -0.1");
  bad([](SearchOptions& s) { s.min_score = 100.01; }, "min_score 100.01");
  bad([&](SearchOptions& s) { s.min_score = nan; }, "min_score nan");
  bad([](SearchOptions& s) { s.max_results = 0; }, "max_results 0");
  bad([](SearchOptions& s) { s.max_results = -2; }, "max_results -2");
  bad([](SearchOptions& s) { s.max_overlap = -0.01; }, "max_overlap -0.01");
  bad([](SearchOptions& s) { s.max_overlap = 1.01; }, "max_overlap 1.01");
  bad([&](SearchOptions& s) { s.max_overlap = nan; }, "max_overlap nan");
  bad([](SearchOptions& s) { s.region = cv::Rect(200, 0, 10, 10); }, "region right of the image");
  bad([](SearchOptions& s) { s.region = cv::Rect(-20, -20, 10, 10); }, "region above-left of the image");
  bad([](SearchOptions& s) { s.region = cv::Rect(10, 10, 0, 10); }, "region of zero width");
  bad([](SearchOptions& s) { s.region = cv::Rect(10, 10, 10, -1); }, "region of negative height");
  bad([](SearchOptions& s) { s.angles = {-20, 0}; }, "angles beyond the model's");
  bad([](SearchOptions& s) { s.angles = {5, 11}; }, "angles beyond the model's");
  bad([](SearchOptions& s) { s.angles = {5, -5}; }, "angles min > max");
  bad([&](SearchOptions& s) { s.angles = {nan, 0}; }, "angles nan");
  bad([&](SearchOptions& s) { s.top_level = model.top_level() + 1; }, "top level too coarse");
  bad([](SearchOptions& s) { s.top_level = -2; }, "top level -2");
  // The limits themselves are fine.
  for (double ms : {0.0, 100.0}) {
    SearchOptions so;
    so.min_score = ms;
    so.max_overlap = ms / 100.0;
    EXPECT_NO_THROW(find_matches(model, img, so)) << ms;
  }
  SearchOptions so;
  so.angles = {-10, 10};
  so.top_level = model.top_level();
  EXPECT_NO_THROW(find_matches(model, img, so));
  so.top_level = 0;
  EXPECT_NO_THROW(find_matches(model, img, so));
}

// A model made for angle 0 only cannot be searched over a range.
TEST(NccSearchInput, ZeroAngleModelRejectsARange) {
  const cv::Mat img = image::random_texture({160, 160}, 95, 2.0);
  const NccModel model = NccModel::create(img(cv::Rect(50, 50, 40, 40)).clone());
  SearchOptions so;
  so.angles = {-1, 1};
  EXPECT_THROW(find_matches(model, img, so), InputError);
  so.angles = kFullCircle;
  EXPECT_THROW(find_matches(model, img, so), InputError);
}

// A lower top level (down to 0, a plain exhaustive search) finds the same.
TEST(NccSearch, AnyTopLevelFindsTheSameCopy) {
  const cv::Mat img = image::random_texture({160, 150}, 96, 2.0);
  const cv::Rect box(41, 37, 64, 64);
  const NccModel model = NccModel::create(img(box).clone());
  ASSERT_GE(model.top_level(), 1);
  for (int l = 0; l <= model.top_level(); ++l) {
    SearchOptions so;
    so.top_level = l;
    const auto found = find_matches(model, img, so);
    ASSERT_EQ(found.size(), 1u) << l;
    EXPECT_NEAR(found[0].score, 100.0, 1e-6) << l;
    EXPECT_NEAR(found[0].x, box.x + 31.5, 0.01) << l;
    EXPECT_NEAR(found[0].y, box.y + 31.5, 0.01) << l;
  }
}

}  // namespace
}  // namespace multiscope::match
