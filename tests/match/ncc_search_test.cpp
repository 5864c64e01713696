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

namespace multiscope::match {
namespace {

using testing::brute_force_best;
using testing::ncc_at;
using testing::score_of;

constexpr AngleRange kFullCircle{-180.0, 180.0};

double angle_error(double a, double b) { return std::abs(wrap_deg(a - b)); }

// Integer box downsampling: small pixel i is the exact mean of big pixels
// [k i, k (i + 1)), so a crop of the big image at offset o shifts the small
// image by exactly o / k px, with no interpolation bias.
cv::Mat box_down(const cv::Mat& big, int k) {
  CV_Assert(big.cols % k == 0 && big.rows % k == 0);
  cv::Mat f, small, out;
  big.convertTo(f, CV_32F);
  cv::resize(f, small, cv::Size(big.cols / k, big.rows / k), 0, 0, cv::INTER_AREA);
  small.convertTo(out, CV_8U);
  return out;
}

cv::Mat add_noise(const cv::Mat& img8, double sigma, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat f, n(img8.size(), CV_32F), out;
  img8.convertTo(f, CV_32F);
  rng.fill(n, cv::RNG::NORMAL, 0.0, sigma);
  f += n;
  f.convertTo(out, CV_8U);
  return out;
}

// Copies the model pixels (mask non-zero, or all) into the scene with the
// model box's top-left at (left, top); everything else keeps the scene.
void paste(cv::Mat& scene, const cv::Mat& model, const cv::Mat& mask, int left, int top) {
  model.copyTo(scene(cv::Rect(left, top, model.cols, model.rows)), mask);
}

// Renders the model into the scene with its centre ((w-1)/2, (h-1)/2) at
// (x, y), turned by angle_deg counter-clockwise (getRotationMatrix2D), blended
// at the edges.
void paste_rotated(cv::Mat& scene, const cv::Mat& model, double x, double y, double angle_deg) {
  const cv::Point2f c(float((model.cols - 1) / 2.0), float((model.rows - 1) / 2.0));
  cv::Mat m = cv::getRotationMatrix2D(c, angle_deg, 1.0);
  m.at<double>(0, 2) += x - c.x;
  m.at<double>(1, 2) += y - c.y;
  cv::Mat mf, vals, ones(model.size(), CV_32F, cv::Scalar(1)), w;
  model.convertTo(mf, CV_32F);
  cv::warpAffine(mf, vals, m, scene.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::warpAffine(ones, w, m, scene.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::Mat sf;
  scene.convertTo(sf, CV_32F);
  cv::Mat out = vals.mul(w) + sf.mul(1.0 - w);
  out.convertTo(scene, CV_8U);
}

cv::Mat ellipse_mask(cv::Size s, bool with_hole) {
  cv::Mat m(s, CV_8UC1, cv::Scalar(0));
  cv::ellipse(m, cv::Point(s.width / 2, s.height / 2), cv::Size(s.width * 9 / 20, s.height * 9 / 20), 0, 0, 360,
              cv::Scalar(255), cv::FILLED);
  if (with_hole)
    cv::rectangle(m, cv::Rect(s.width / 3, s.height / 3, std::max(1, s.width / 5), std::max(1, s.height / 4)),
                  cv::Scalar(0), cv::FILLED);
  return m;
}

bool finite(const Match& m) {
  return std::isfinite(m.x) && std::isfinite(m.y) && std::isfinite(m.angle_deg) && std::isfinite(m.score) &&
         std::isfinite(m.r);
}

// ---------------------------------------------------------------------------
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
