// The focus measures: each against its definition spelt out in doubles, over
// ROIs and masks; the bad regions; and the exposure invariance of `auto` on
// real images (unpacked by scripts/fetch-test-data.sh), each frame of a
// synthetic focus stack scaled by its own gain and offset.
#include "multiscope/focus/measures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/testdata.h"
#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::focus {
namespace {

// The definitions, pixel by pixel in doubles, over the counted pixels: those
// of roi (or the image) and the mask whose 3x3 neighbourhood is inside.
double reference(const cv::Mat& img, Measure m, cv::Rect roi, const cv::Mat& mask) {
  if (roi.empty()) roi = {0, 0, img.cols, img.rows};
  auto I = [&](int x, int y) { return double(img.at<uint8_t>(y, x)); };
  double n = 0, s1 = 0, s2 = 0, sob = 0, l1 = 0, l2 = 0, br = 0;
  for (int y = std::max(roi.y, 1); y < std::min(roi.y + roi.height, img.rows - 1); ++y)
    for (int x = std::max(roi.x, 1); x < std::min(roi.x + roi.width, img.cols - 1); ++x) {
      if (!mask.empty() && !mask.at<uint8_t>(y, x)) continue;
      const double v = I(x, y);
      const double gx =
          I(x + 1, y - 1) + 2 * I(x + 1, y) + I(x + 1, y + 1) - I(x - 1, y - 1) - 2 * I(x - 1, y) - I(x - 1, y + 1);
      const double gy =
          I(x - 1, y + 1) + 2 * I(x, y + 1) + I(x + 1, y + 1) - I(x - 1, y - 1) - 2 * I(x, y - 1) - I(x + 1, y - 1);
      const double l = I(x, y - 1) + I(x, y + 1) + I(x - 1, y) + I(x + 1, y) - 4 * v;
      const double dx = I(x + 1, y) - I(x - 1, y), dy = I(x, y + 1) - I(x, y - 1);
      n += 1, s1 += v, s2 += v * v, sob += gx * gx + gy * gy, l1 += l, l2 += l * l, br += dx * dx + dy * dy;
    }
  const double mean = s1 / n, var = s2 / n - mean * mean;
  switch (m) {
    case Measure::normalized_variance:
      return var / mean;
    case Measure::tenengrad:
      return sob / n;
    case Measure::variance_of_laplacian:
      return l2 / n - (l1 / n) * (l1 / n);
    case Measure::brenner:
      return br / n;
    default:
      break;
  }
  // Less the rounding noise's share: variance 1/12, Tenengrad 24 / 12.
  return std::max(0.0, sob / n - 2) / (64 * (var - 1.0 / 12));
}

TEST(FocusMeasures, EachIsItsDefinitionOverImagesRoisAndMasks) {
  const cv::Mat img = image::random_texture({203, 151}, 3, 1.5, 10, 245);
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8U);
  cv::circle(mask, {90, 70}, 55, 255, cv::FILLED);
  const cv::Rect roi(40, 20, 130, 101), edge(0, 0, 50, 40);  // edge: touches the border
  for (Measure m : all_measures())
    for (const Region& r : {Region{}, Region{roi, {}}, Region{edge, {}}, Region{{}, mask}, Region{roi, mask}}) {
      const double want = reference(img, m, r.roi, r.mask), got = sharpness(img, m, r);
      EXPECT_NEAR(got, want, 1e-9 * std::abs(want)) << to_string(m) << " roi " << r.roi << " mask " << !r.mask.empty();
    }
  // A region wider than one 512-pixel block, and an odd width.
  const cv::Mat wide = image::random_texture({1100, 9}, 4, 1.0, 0, 255);
  for (Measure m : all_measures()) EXPECT_NEAR(sharpness(wide, m), reference(wide, m, {}, {}), 1e-9) << to_string(m);
}

TEST(FocusMeasures, NamesRoundTripAndAutoIsNormalizedTenengrad) {
  for (Measure m : all_measures()) EXPECT_EQ(measure_from_string(to_string(m)), m);
  EXPECT_EQ(measure_from_string("auto"), Measure::automatic);
  EXPECT_EQ(resolve(Measure::automatic), Measure::normalized_tenengrad);
  EXPECT_EQ(resolve(Measure::brenner), Measure::brenner);
  try {
    measure_from_string("sharpest");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tenengrad"), std::string::npos) << e.what();  // lists the known names
  }
}

TEST(FocusMeasures, AFlatRegionScoresZeroAndBadRegionsAreInputErrors) {
  const cv::Mat flat(40, 40, CV_8U, cv::Scalar(90));
  for (Measure m : all_measures()) EXPECT_EQ(sharpness(flat, m), 0.0) << to_string(m);
  const cv::Mat img = image::random_texture({64, 48}, 1);
  EXPECT_THROW(sharpness(cv::Mat(), Measure::tenengrad), InputError);
  EXPECT_THROW(sharpness(cv::Mat(10, 10, CV_8UC3), Measure::tenengrad), InputError);
  EXPECT_THROW(sharpness(img, Measure::tenengrad, {{60, 0, 10, 10}, {}}), InputError);  // out on the right
  EXPECT_THROW(sharpness(img, Measure::tenengrad, {{-1, 0, 10, 10}, {}}), InputError);
  EXPECT_THROW(sharpness(img, Measure::tenengrad, {{0, 0, 1, 48}, {}}), InputError);  // only border pixels
  EXPECT_THROW(sharpness(img, Measure::tenengrad, {{}, cv::Mat::zeros(10, 10, CV_8U)}), InputError);
  EXPECT_THROW(sharpness(img, Measure::tenengrad, {{}, cv::Mat::zeros(img.size(), CV_8U)}), InputError);
}

TEST(FocusMeasures, BlurLowersEveryMeasure) {
  const cv::Mat img = image::random_texture({320, 240}, 9, 1.2, 30, 220);
  for (Measure m : all_measures()) {
    double last = INFINITY;
    for (double sigma : {0.0, 0.6, 1.2, 2.4, 4.8}) {
      cv::Mat b = img.clone();
      if (sigma > 0) cv::GaussianBlur(img, b, {}, sigma);
      const double s = sharpness(b, m);
      EXPECT_LT(s, last) << to_string(m) << " sigma " << sigma;
      last = s;
    }
  }
}

// A focus stack of a real image: Gaussian blurs of growing sigma, each frame
// then exposed with its own random gain and offset (and quantised to 8 bits,
// as a camera would). `auto` must rank the frames by blur alone; Tenengrad,
// which grows with the square of the gain, is shown to be fooled by the same
// stacks, so that they do test the invariance.
struct StackRanking {
  bool auto_in_order = true, tenengrad_in_order = true;
};

StackRanking rank_stack(const cv::Mat& img, uint64_t seed) {
  // The scene in grey levels 10..180, so that gains up to 1.3 and offsets up
  // to 20 do not saturate: the frames differ by exposure and blur alone.
  cv::Mat scene;
  img.convertTo(scene, CV_32F, 170.0 / 255, 10);
  cv::RNG rng(seed);
  StackRanking r;
  double last_auto = INFINITY, last_ten = INFINITY;
  for (double sigma : {0.0, 0.8, 1.6, 2.4, 3.5, 5.0}) {
    cv::Mat b = scene.clone();
    if (sigma > 0) cv::GaussianBlur(scene, b, {}, sigma);
    const double gain = rng.uniform(0.4, 1.3), offset = rng.uniform(-4.0, 20.0);
    cv::Mat frame;
    b.convertTo(frame, CV_8U, gain, offset);
    const double a = sharpness(frame, Measure::automatic), t = sharpness(frame, Measure::tenengrad);
    r.auto_in_order = r.auto_in_order && a < last_auto;
    r.tenengrad_in_order = r.tenengrad_in_order && t < last_ten;
    last_auto = a, last_ten = t;
  }
  return r;
}

TEST(FocusMeasures, AutoRanksARealStackShotAtDifferentExposures) {
  const char* dir = "usr/lib/python3/dist-packages/skimage/data";
  int stacks = 0, tenengrad_fooled = 0;
  for (const char* name : {"cell.png", "camera.png", "coins.png", "moon.png", "brick.png", "grass.png"}) {
    const cv::Mat img = ::multiscope::testing::read_testdata_or_empty(dir, name);
    if (img.empty()) continue;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const StackRanking r = rank_stack(img, seed);
      EXPECT_TRUE(r.auto_in_order) << name << " seed " << seed;
      tenengrad_fooled += r.tenengrad_in_order ? 0 : 1;
      ++stacks;
    }
  }
  if (stacks == 0)
    GTEST_SKIP() << (::multiscope::testing::testdata_root() / dir).string()
                 << " is absent: run `make testdata` (scripts/fetch-test-data.sh) or set MULTISCOPE_TESTDATA";
  std::printf("[ figures  ] %d real stacks at mixed exposures; tenengrad misranks %d of them\n", stacks,
              tenengrad_fooled);
  EXPECT_GT(tenengrad_fooled, 0) << "the stacks do not test exposure invariance";
}

TEST(FocusMeasures, AutoIsTheSameForAFrameOnlyBrighterOrDarker) {
  LOAD_OR_SKIP(img, "usr/lib/python3/dist-packages/skimage/data", "cell.png");
  // The scene a camera sees is continuous: the image, smoothed a little, in
  // float; each exposure rounds it to 8 bits afresh.
  cv::Mat scene;
  img.convertTo(scene, CV_32F, 170.0 / 255, 10);
  cv::GaussianBlur(scene, scene, {}, 0.5);
  auto exposed = [&](double gain, double offset) {
    cv::Mat f;
    scene.convertTo(f, CV_8U, gain, offset);
    return f;
  };
  const cv::Mat base = exposed(1.0, 0.0);
  const double a = sharpness(base, Measure::automatic), t = sharpness(base, Measure::tenengrad);
  for (const auto& [gain, offset] : {std::pair{0.47, 20.0}, std::pair{0.71, -8.0}, std::pair{1.18, 5.0}}) {
    const cv::Mat f = exposed(gain, offset);
    EXPECT_NEAR(sharpness(f, Measure::automatic) / a, 1.0, 0.03) << gain << " " << offset;
    EXPECT_GT(std::abs(sharpness(f, Measure::tenengrad) / t - 1), 0.3) << gain << " " << offset;
  }
}

}  // namespace
}  // namespace multiscope::focus
