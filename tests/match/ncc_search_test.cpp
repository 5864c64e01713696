#include "multiscope/match/ncc_search.h"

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

// Against the exhaustive reference.

struct RandomCase {
  uint64_t seed;
  cv::Mat model, mask, image;
  std::optional<cv::Rect> region;
  double min_score;
  std::string desc;
};

// Seeded random case: a model of 16..96 px a side (odd, even, non-square) in
// an image, either pasted at a random integer position (masked-out pixels keep
// the scene's texture: garbage under the mask) or absent, so that the best is
// some near-match of plain texture.
RandomCase make_case(uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uni = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  RandomCase c;
  c.seed = seed;
  const int w = uni(16, 96), h = uni(16, 96);
  const int W = uni(w + 4, std::max(w + 4, 220)), H = uni(h + 4, std::max(h + 4, 200));
  const double sigma = 1.5 + 0.25 * uni(0, 6);
  const bool pasted = uni(0, 2) != 0;
  const int mask_kind = uni(0, 3);  // 0, 1: none; 2: ellipse; 3: ellipse with a hole
  c.image = image::random_texture({W, H}, seed * 7 + 1, sigma);
  c.model = image::random_texture({w, h}, seed * 7 + 2, sigma);
  if (mask_kind >= 2) c.mask = ellipse_mask({w, h}, mask_kind == 3);
  std::ostringstream d;
  d << "seed " << seed << ": model " << w << "x" << h << " image " << W << "x" << H << " sigma " << sigma
    << (c.mask.empty()   ? ""
        : mask_kind == 3 ? " mask ellipse+hole"
                         : " mask ellipse");
  int paste_left = 0, paste_top = 0;
  if (pasted) {
    paste_left = uni(0, W - w), paste_top = uni(0, H - h);
    paste(c.image, c.model, c.mask, paste_left, paste_top);
    c.min_score = 50;
    d << " pasted at " << paste_left << "," << paste_top;
  } else {
    const double choices[] = {2, 5, 15, 30};
    c.min_score = choices[uni(0, 3)];
    d << " not pasted";
  }
  if (uni(0, 4) < 2) {
    // Mostly a region around some feasible centre pixel (of any size, clipped
    // to the image); sometimes any rect, which may hold no feasible centre.
    const int rw = uni(1, W), rh = uni(1, H);
    cv::Rect r(uni(0, W - rw), uni(0, H - rh), rw, rh);
    if (uni(0, 7) != 0) {
      // Around the pasted copy's centre half of the time, else any feasible one.
      const cv::Rect s = c.mask.empty() ? cv::Rect(0, 0, w, h) : cv::boundingRect(c.mask);
      int left = uni(-s.x, W - s.x - s.width), top = uni(-s.y, H - s.y - s.height);
      if (pasted && uni(0, 1)) left = paste_left, top = paste_top;
      const int px = int(std::floor(left + (w - 1) / 2.0 + 0.5)), py = int(std::floor(top + (h - 1) / 2.0 + 0.5));
      r = cv::Rect(px - uni(0, rw - 1), py - uni(0, rh - 1), rw, rh) & cv::Rect(0, 0, W, H);
    }
    c.region = r;
    d << " region " << r.x << "," << r.y << "," << r.width << "," << r.height;
  }
  d << " min_score " << c.min_score;
  c.desc = d.str();
  return c;
}

enum class Outcome { kNoFeasiblePlacement, kBelowMinimum, kCompared };

Outcome check_against_brute_force(const RandomCase& c, bool subpixel) {
  SCOPED_TRACE(c.desc + (subpixel ? " subpixel" : ""));
  const auto bf = brute_force_best(c.model, c.mask, c.image, c.region);
  const NccModel model = NccModel::create(c.model, c.mask);
  SearchOptions so;
  so.min_score = c.min_score;
  so.region = c.region;
  so.subpixel = subpixel;
  if (!bf.found) {
    // No placement has its centre pixel in the region: bad input, said so
    // (it used to be a silent empty answer).
    EXPECT_THROW(find_matches(model, c.image, so), InputError);
    return Outcome::kNoFeasiblePlacement;
  }
  const auto found = find_matches(model, c.image, so);
  const double bf_score = score_of(bf.r);
  if (bf_score < c.min_score - 1e-9) {
    // Nothing passes the minimum anywhere: nothing may be reported.
    EXPECT_TRUE(found.empty()) << "brute-force best score " << bf_score << " at " << bf.x << "," << bf.y
                               << "; reported " << found[0].x << "," << found[0].y << " score " << found[0].score;
    return Outcome::kBelowMinimum;
  }
  // The global best passes the minimum: it must be the reported best.
  EXPECT_EQ(found.size(), 1u) << "brute-force best score " << bf_score << " r " << bf.r << " at " << bf.x << ","
                              << bf.y;
  if (found.empty()) return Outcome::kCompared;
  const Match& m = found[0];
  EXPECT_TRUE(finite(m));
  EXPECT_LT(std::abs(m.x - bf.x), 0.5) << "brute-force best at " << bf.x << "," << bf.y << " r " << bf.r
                                       << "; reported " << m.x << "," << m.y << " r " << m.r;
  EXPECT_LT(std::abs(m.y - bf.y), 0.5) << "brute-force best at " << bf.x << "," << bf.y << " r " << bf.r
                                       << "; reported " << m.x << "," << m.y << " r " << m.r;
  EXPECT_EQ(m.angle_deg, 0.0);
  // r is that of the nearest pixel placement of the reported position.
  const int left = int(std::lround(m.x - (c.model.cols - 1) / 2.0));
  const int top = int(std::lround(m.y - (c.model.rows - 1) / 2.0));
  const auto r_here = ncc_at(c.model, c.mask, c.image, left, top);
  EXPECT_TRUE(r_here.has_value()) << "reported placement " << left << "," << top << " leaves the image";
  if (r_here) {
    EXPECT_NEAR(m.r, *r_here, 1e-6);
  }
  EXPECT_NEAR(m.r, bf.r, 1e-6);
  EXPECT_NEAR(m.score, score_of(m.r), 1e-9);
  return Outcome::kCompared;
}

// Runs the seeds and checks that the mix covers every kind of case.
void run_brute_force_cases(uint64_t first, uint64_t last, bool subpixel) {
  int outcomes[3] = {0, 0, 0}, masked = 0, regions = 0, pasted = 0;
  for (uint64_t seed = first; seed <= last; ++seed) {
    const RandomCase c = make_case(seed);
    ++outcomes[int(check_against_brute_force(c, subpixel))];
    masked += !c.mask.empty();
    regions += c.region.has_value();
    pasted += c.min_score == 50;
  }
  std::cout << "[ figures  ] " << (last - first + 1) << " cases: " << outcomes[2] << " compared, " << outcomes[1]
            << " below the minimum score, " << outcomes[0] << " with no feasible centre in the region; " << masked
            << " masked, " << regions << " with a region, " << pasted << " with a pasted copy\n";
  EXPECT_GT(outcomes[2], int(last - first) * 2 / 5);
  EXPECT_GT(outcomes[1], 0);
  EXPECT_GT(masked, 0);
  EXPECT_GT(regions, 0);
  EXPECT_GT(pasted, 0);
}

// The pyramid search must return the exhaustive argmax (position and r) at
// angle 0, with and without masks and regions, for copies and near-matches.
TEST(NccSearchBruteForce, PixelGridResultIsTheExhaustiveArgmax) { run_brute_force_cases(1, 120, false); }

// With sub-pixel refinement the result stays within half a pixel of the
// exhaustive argmax, and r is still that of the nearest pixel placement.
TEST(NccSearchBruteForce, SubpixelResultStaysAtTheExhaustiveArgmax) { run_brute_force_cases(1001, 1060, true); }

// An exact copy scores 100 and is found at its integer position.
TEST(NccSearch, ExactCopyScoresHundred) {
  const cv::Mat img = image::random_texture({240, 200}, 3, 2.0);
  for (const cv::Rect box :
       {cv::Rect(50, 40, 64, 64), cv::Rect(101, 77, 47, 33), cv::Rect(0, 0, 48, 40), cv::Rect(192, 160, 48, 40)}) {
    SCOPED_TRACE(::testing::Message() << box);
    const NccModel model = NccModel::create(img(box).clone());
    for (bool sub : {false, true}) {
      SearchOptions so;
      so.subpixel = sub;
      const auto found = find_matches(model, img, so);
      ASSERT_EQ(found.size(), 1u);
      EXPECT_NEAR(found[0].score, 100.0, 1e-6);
      EXPECT_NEAR(found[0].x, box.x + (box.width - 1) / 2.0, 0.01);
      EXPECT_NEAR(found[0].y, box.y + (box.height - 1) / 2.0, 0.01);
    }
  }
}

// ---------------------------------------------------------------------------
// Sub-pixel accuracy on exactly shifted scenes (translation only).

struct ShiftedScenes {
  int k;
  cv::Size small;
  cv::Mat big;
  cv::Mat at(int ox, int oy) const { return box_down(big(cv::Rect(ox, oy, small.width * k, small.height * k)), k); }
};

struct RmsFigures {
  double rms = 0, worst = 0;
  int n = 0;
};

RmsFigures subpixel_rms(double texture_sigma, double noise_sigma, cv::Size model_size, uint64_t seed) {
  // Texture sigma in small-image pixels; k = 8 gives shifts in 1/8 px steps.
  ShiftedScenes s{8, {160, 160}, {}};
  s.big = image::random_texture({s.small.width * s.k + s.k, s.small.height * s.k + s.k}, seed, texture_sigma * s.k);
  const cv::Mat base = s.at(0, 0);
  const cv::Rect box((s.small.width - model_size.width) / 2 - 3, (s.small.height - model_size.height) / 2 + 2,
                     model_size.width, model_size.height);
  const NccModel model = NccModel::create(base(box).clone());
  const double cx = box.x + (box.width - 1) / 2.0, cy = box.y + (box.height - 1) / 2.0;
  RmsFigures f;
  double sum2 = 0;
  for (int oy = 0; oy < s.k; ++oy)
    for (int ox = 0; ox < s.k; ++ox) {
      cv::Mat scene = s.at(ox, oy);
      if (noise_sigma > 0) scene = add_noise(scene, noise_sigma, seed * 1000 + oy * s.k + ox);
      const auto found = find_matches(model, scene);
      EXPECT_EQ(found.size(), 1u) << "offset " << ox << "," << oy;
      if (found.empty()) continue;
      // Big-image offset o moves the content by -o/k small pixels.
      const double ex = cx - double(ox) / s.k, ey = cy - double(oy) / s.k;
      const double e2 = std::pow(found[0].x - ex, 2) + std::pow(found[0].y - ey, 2);
      sum2 += e2;
      f.worst = std::max(f.worst, std::sqrt(e2));
      ++f.n;
    }
  f.rms = f.n ? std::sqrt(sum2 / f.n) : std::numeric_limits<double>::infinity();
  return f;
}

void report(const std::string& name, const RmsFigures& f) {
  std::cout << "[ figures  ] " << name << ": RMS " << f.rms << " px, worst " << f.worst << " px over " << f.n
            << " shifts\n";
  ::testing::Test::RecordProperty(name + "_rms_px", std::to_string(f.rms));
  ::testing::Test::RecordProperty(name + "_worst_px", std::to_string(f.worst));
}

// Noiseless: RMS position error (radial) at most 0.05 px over 64 shifts.
TEST(NccSearchSubpixel, NoiselessRmsWithinFiveHundredths) {
  for (double sigma : {2.0, 3.0})
    for (cv::Size ms : {cv::Size(64, 64), cv::Size(47, 39)}) {
      const std::string name = "noiseless_sigma" + std::to_string(int(sigma)) + "_" + std::to_string(ms.width) + "x" +
                               std::to_string(ms.height);
      const RmsFigures f = subpixel_rms(sigma, 0.0, ms, 11 + uint64_t(sigma));
      report(name, f);
      EXPECT_EQ(f.n, 64);
      EXPECT_LE(f.rms, 0.05) << name;
    }
}

// Grey-level noise sigma 2 on the scene: RMS at most 0.1 px.
TEST(NccSearchSubpixel, NoisyRmsWithinATenth) {
  for (double sigma : {2.0, 3.0})
    for (cv::Size ms : {cv::Size(64, 64), cv::Size(47, 39)}) {
      const std::string name = "noise2_sigma" + std::to_string(int(sigma)) + "_" + std::to_string(ms.width) + "x" +
                               std::to_string(ms.height);
      const RmsFigures f = subpixel_rms(sigma, 2.0, ms, 21 + uint64_t(sigma));
      report(name, f);
      EXPECT_EQ(f.n, 64);
      EXPECT_LE(f.rms, 0.1) << name;
    }
}

// ---------------------------------------------------------------------------
// Rotation.

// Scenes rendered at 4x on a smooth texture, turned about the model centre by
// warpAffine, then box-downsampled: no aliasing, no interpolation bias at the
// small scale.
TEST(NccSearchRotation, FindsAnyAngleOverTheFullCircle) {
  const int k = 4;
  const cv::Size small(200, 200);
  const cv::Mat big = image::random_texture({small.width * k, small.height * k}, 5, 2.5 * k);
  const cv::Mat base = box_down(big, k);
  const cv::Rect box(68, 70, 64, 60);
  const double cx = box.x + (box.width - 1) / 2.0, cy = box.y + (box.height - 1) / 2.0;
  ModelOptions mo;
  mo.angles = kFullCircle;
  const NccModel model = NccModel::create(base(box).clone(), {}, mo);
  SearchOptions so;
  so.angles = kFullCircle;
  // Small-image point p sits at k p + (k - 1) / 2 in the big image.
  auto to_big = [&](double p) { return k * p + (k - 1) / 2.0; };
  struct Truth {
    double x, y, angle;
  };
  double worst_pos = 0, worst_ang = 0;
  for (const Truth t :
       {Truth{100.0, 100.0, 7.3}, Truth{97.3, 102.6, -33.8}, Truth{101.55, 98.2, 121.4}, Truth{99.8, 99.1, 179.6},
        Truth{100.4, 101.9, -179.2}, Truth{98.6, 100.75, 90.0}, Truth{102.1, 97.4, -64.55}, Truth{100.25, 99.5, 0.0},
        Truth{99.0, 100.0, 45.0}, Truth{101.0, 98.9, -118.35}}) {
    SCOPED_TRACE(::testing::Message() << "truth " << t.x << "," << t.y << " angle " << t.angle);
    const cv::Mat scene_big = image::place(big, big.size(), to_big(cx), to_big(cy), to_big(t.x), to_big(t.y), t.angle);
    const cv::Mat scene = box_down(scene_big, k);
    const auto found = find_matches(model, scene, so);
    ASSERT_EQ(found.size(), 1u);
    const Match& m = found[0];
    const double pe = std::hypot(m.x - t.x, m.y - t.y), ae = angle_error(m.angle_deg, t.angle);
    worst_pos = std::max(worst_pos, pe), worst_ang = std::max(worst_ang, ae);
    EXPECT_LE(pe, 0.1) << "found " << m.x << "," << m.y << " angle " << m.angle_deg << " score " << m.score;
    EXPECT_LE(ae, 0.05) << "found " << m.x << "," << m.y << " angle " << m.angle_deg << " score " << m.score;
    EXPECT_GT(m.score, 90.0);
    EXPECT_LE(m.angle_deg, 180.0);
    EXPECT_GT(m.angle_deg, -180.0);
  }
  std::cout << "[ figures  ] rotation: worst position error " << worst_pos << " px, worst angle error " << worst_ang
            << " deg\n";
  RecordProperty("rotation_worst_px", std::to_string(worst_pos));
  RecordProperty("rotation_worst_deg", std::to_string(worst_ang));
}

// Seeded random poses (any angle, any sub-pixel position) of an odd,
// non-square model, rendered the same way.
TEST(NccSearchRotation, RandomPosesOfAnOddModel) {
  const int k = 4;
  const cv::Size small(180, 170);
  const cv::Mat big = image::random_texture({small.width * k, small.height * k}, 6, 2.5 * k);
  const cv::Rect box(62, 61, 57, 45);
  const double cx = box.x + 28.0, cy = box.y + 22.0;
  ModelOptions mo;
  mo.angles = kFullCircle;
  const NccModel model = NccModel::create(box_down(big, k)(box).clone(), {}, mo);
  SearchOptions so;
  so.angles = kFullCircle;
  auto to_big = [&](double p) { return k * p + (k - 1) / 2.0; };
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> angle(-180.0, 180.0), pos(-6.0, 6.0);
  double worst_pos = 0, worst_ang = 0;
  for (int i = 0; i < 40; ++i) {
    const double a = angle(rng), x = 90.0 + pos(rng), y = 85.0 + pos(rng);
    SCOPED_TRACE(::testing::Message() << "truth " << x << "," << y << " angle " << a);
    const cv::Mat scene = box_down(image::place(big, big.size(), to_big(cx), to_big(cy), to_big(x), to_big(y), a), k);
    const auto found = find_matches(model, scene, so);
    ASSERT_EQ(found.size(), 1u);
    const double pe = std::hypot(found[0].x - x, found[0].y - y), ae = angle_error(found[0].angle_deg, a);
    worst_pos = std::max(worst_pos, pe), worst_ang = std::max(worst_ang, ae);
    EXPECT_LE(pe, 0.1) << "found " << found[0].x << "," << found[0].y << " angle " << found[0].angle_deg;
    EXPECT_LE(ae, 0.05) << "found " << found[0].x << "," << found[0].y << " angle " << found[0].angle_deg;
  }
  std::cout << "[ figures  ] rotation, 40 random poses of a 57x45 model: worst position error " << worst_pos
            << " px, worst angle error " << worst_ang << " deg\n";
  RecordProperty("rotation_random_worst_px", std::to_string(worst_pos));
  RecordProperty("rotation_random_worst_deg", std::to_string(worst_ang));
}

// A narrow range searches only that range, and finds a pose inside it.
TEST(NccSearchRotation, NarrowRangeFindsTheAngleInside) {
  const int k = 4;
  const cv::Mat big = image::random_texture({800, 800}, 8, 2.5 * k);
  const cv::Mat base = box_down(big, k);
  const cv::Rect box(70, 70, 60, 60);
  ModelOptions mo;
  mo.angles = {-20, 20};
  const NccModel model = NccModel::create(base(box).clone(), {}, mo);
  SearchOptions so;
  so.angles = {-20, 20};
  const double c = box.x + 29.5;
  for (double a : {-17.6, -3.2, 0.0, 11.9, 19.5}) {
    const cv::Mat scene =
        box_down(image::place(big, big.size(), 4 * c + 1.5, 4 * c + 1.5, 4 * 101.3 + 1.5, 4 * 98.7 + 1.5, a), k);
    const auto found = find_matches(model, scene, so);
    ASSERT_EQ(found.size(), 1u) << a;
    EXPECT_LE(angle_error(found[0].angle_deg, a), 0.05) << a << " found " << found[0].angle_deg;
    EXPECT_LE(std::hypot(found[0].x - 101.3, found[0].y - 98.7), 0.1) << a;
  }
}

// ---------------------------------------------------------------------------
// Invariance and masks.

// r is invariant to the image's gain and offset (exact integer maps, no
// saturation), so the pose and r must not change.
TEST(NccSearch, GainAndOffsetDoNotChangePoseOrScore) {
  const cv::Mat tex = image::random_texture({260, 220}, 9, 2.5, 10, 120);
  cv::Mat scene = image::random_texture({260, 220}, 10, 2.5, 10, 120);
  const cv::Mat model_img = tex(cv::Rect(40, 40, 56, 56)).clone();
  paste_rotated(scene, model_img, 150.3, 110.6, 12.0);
  ModelOptions mo;
  mo.angles = {-30, 30};
  const NccModel model = NccModel::create(model_img, {}, mo);
  SearchOptions so;
  so.angles = mo.angles;
  const auto ref = find_matches(model, scene, so);
  ASSERT_EQ(ref.size(), 1u);
  struct Map {
    double a, b;
  };
  for (const Map g : {Map{2, 7}, Map{1, 100}, Map{1, -10}, Map{2, 0}}) {
    SCOPED_TRACE(::testing::Message() << "gain " << g.a << " offset " << g.b);
    cv::Mat s2;
    scene.convertTo(s2, CV_8U, g.a, g.b);
    double lo, hi;
    cv::Mat s2f;
    scene.convertTo(s2f, CV_64F, g.a, g.b);
    cv::minMaxLoc(s2f, &lo, &hi);
    ASSERT_TRUE(lo >= 0 && hi <= 255);  // no saturation: the map is exact
    const auto m = find_matches(model, s2, so);
    ASSERT_EQ(m.size(), 1u);
    EXPECT_NEAR(m[0].r, ref[0].r, 1e-6);
    EXPECT_NEAR(m[0].x, ref[0].x, 1e-4);
    EXPECT_NEAR(m[0].y, ref[0].y, 1e-4);
    EXPECT_NEAR(m[0].angle_deg, ref[0].angle_deg, 1e-4);
  }
}

}  // namespace
}  // namespace multiscope::match
