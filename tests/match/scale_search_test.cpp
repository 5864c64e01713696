// Scale searched with the angle (a zoom knob that was turned, focus
// breathing): the model found at its scale within 0.1 %, on synthetic
// texture and on real photographs, and scale 1 reported when scale is not
// searched.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "common/testdata.h"
#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"
#include "multiscope/match/ncc_search.h"

namespace multiscope::match {
namespace {

constexpr AngleRange kFullCircle{-180.0, 180.0};
constexpr ScaleRange kTenPercent{0.9, 1.1};
const char* kSkimage = "usr/lib/python3/dist-packages/skimage/data";

double angle_error(double a, double b) { return std::abs(wrap_deg(a - b)); }

// `src` turned by angle_deg and scaled by `scale` about the centre of `box`,
// which lands at (cx, cy) of an image of `size`; grey-level noise sigma 2.
cv::Mat scaled_scene(const cv::Mat& src, cv::Rect box, cv::Size size, double cx, double cy, double angle_deg,
                     double scale, uint64_t seed) {
  const double sx = box.x + (box.width - 1) / 2.0, sy = box.y + (box.height - 1) / 2.0;
  cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(float(sx), float(sy)), angle_deg, scale);
  m.at<double>(0, 2) += cx - sx;
  m.at<double>(1, 2) += cy - sy;
  cv::Mat f;
  cv::warpAffine(src, f, m, size, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  f.convertTo(f, CV_32F);
  cv::Mat n(f.size(), CV_32F);
  cv::RNG(seed).fill(n, cv::RNG::NORMAL, 0, 2.0);
  f += n;
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

NccModel scale_model(const cv::Mat& img, const cv::Mat& mask = {}) {
  ModelOptions mo;
  mo.angles = kFullCircle;
  mo.scales = kTenPercent;
  return NccModel::create(img, mask, mo);
}

SearchOptions scale_search() {
  SearchOptions so;
  so.angles = kFullCircle;
  so.scales = kTenPercent;
  return so;
}

// Over +-10 % and the full circle: scale within 0.1 %, position within 0.05
// px, angle within 0.05 degrees.
TEST(ScaleSearch, SyntheticTextureWithinATenthOfAPercent) {
  const cv::Mat tex = image::random_texture({900, 900}, 42, 2.5);
  const cv::Rect box(386, 386, 128, 128);
  const NccModel model = scale_model(tex(box).clone());
  double worst = 0;
  uint64_t seed = 1;
  for (double s : {0.9, 0.93, 0.967, 1.0, 1.013, 1.05, 1.1})
    for (double a : {0.0, 23.0, -141.3}) {
      SCOPED_TRACE(::testing::Message() << "scale " << s << " angle " << a);
      const cv::Mat scene = scaled_scene(tex, box, {512, 512}, 281.3, 230.6, a, s, seed++);
      const auto found = find_matches(model, scene, scale_search());
      ASSERT_EQ(found.size(), 1u);
      const Match& m = found[0];
      worst = std::max(worst, std::abs(m.scale / s - 1));
      EXPECT_LE(std::abs(m.scale / s - 1), 0.001) << "scale " << m.scale;
      EXPECT_LE(std::hypot(m.x - 281.3, m.y - 230.6), 0.05) << m.x << "," << m.y;
      EXPECT_LE(angle_error(m.angle_deg, a), 0.05) << m.angle_deg;
      EXPECT_GE(m.score, 90.0);
    }
  std::cout << "[ figures  ] synthetic scale 0.9..1.1 over the full circle: worst scale error " << 100 * worst
            << " %\n";
}

// scikit-image's photographs, a patch of each scaled by 0.94 and 1.07 and
// turned: the same 0.1 %.
TEST(ScaleSearch, RealPhotographsWithinATenthOfAPercent) {
  struct Photo {
    const char* name;
    cv::Rect box;
  };
  const Photo photos[] = {{"camera.png", {180, 70, 112, 100}},
                          {"coins.png", {170, 90, 72, 72}},
                          {"moon.png", {270, 70, 120, 100}},
                          {"astronaut.png", {170, 50, 128, 128}}};
  int ran = 0;
  double worst = 0;
  for (const Photo& p : photos) {
    const cv::Mat img = ::multiscope::testing::read_testdata_or_empty(kSkimage, p.name);
    if (img.empty()) continue;
    ++ran;
    const NccModel model = scale_model(img(p.box).clone());
    for (double s : {0.94, 1.07}) {
      SCOPED_TRACE(::testing::Message() << p.name << " scale " << s);
      const double cx = img.cols * 0.5 + 0.3, cy = img.rows * 0.5 + 0.6, a = -37.0;
      const auto found = find_matches(model, scaled_scene(img, p.box, img.size(), cx, cy, a, s, 9), scale_search());
      ASSERT_EQ(found.size(), 1u);
      const Match& m = found[0];
      worst = std::max(worst, std::abs(m.scale / s - 1));
      EXPECT_LE(std::abs(m.scale / s - 1), 0.001) << "scale " << m.scale;
      EXPECT_LE(std::hypot(m.x - cx, m.y - cy), 0.2) << m.x << "," << m.y;
      EXPECT_LE(angle_error(m.angle_deg, a), 0.1) << m.angle_deg;
      EXPECT_GE(m.score, 80.0);
    }
  }
  if (ran == 0) GTEST_SKIP() << "the photographs are absent: run `make testdata`";
  std::cout << "[ figures  ] photographs scaled 0.94 and 1.07: worst scale error " << 100 * worst << " %\n";
}

// A masked model (an ellipse) scales the same way.
TEST(ScaleSearch, MaskedModel) {
  const cv::Mat tex = image::random_texture({600, 600}, 7, 2.0);
  const cv::Rect box(250, 260, 96, 72);
  cv::Mat mask(box.size(), CV_8UC1, cv::Scalar(0));
  cv::ellipse(mask, cv::Point(48, 36), cv::Size(44, 32), 0, 0, 360, cv::Scalar(255), cv::FILLED);
  const NccModel model = scale_model(tex(box).clone(), mask);
  const auto found =
      find_matches(model, scaled_scene(tex, box, {400, 360}, 190.4, 170.7, 61.0, 1.085, 3), scale_search());
  ASSERT_EQ(found.size(), 1u);
  EXPECT_LE(std::abs(found[0].scale / 1.085 - 1), 0.001) << found[0].scale;
  EXPECT_LE(std::hypot(found[0].x - 190.4, found[0].y - 170.7), 0.05);
  EXPECT_LE(angle_error(found[0].angle_deg, 61.0), 0.05);
}

// Without a scale range the match's scale is 1; a scale model searched at one
// scale reports exactly that scale.
TEST(ScaleSearch, ScaleOneWhenNotSearchedAndTheSingleScaleWhenFixed) {
  const cv::Mat tex = image::random_texture({700, 700}, 11, 2.5);
  const cv::Rect box(300, 300, 100, 100);
  const cv::Mat scene = scaled_scene(tex, box, {400, 400}, 200.2, 190.7, 12.0, 1.0, 5);
  ModelOptions mo;
  mo.angles = kFullCircle;
  SearchOptions so;
  so.angles = kFullCircle;
  const auto plain = find_matches(NccModel::create(tex(box).clone(), {}, mo), scene, so);
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_EQ(plain[0].scale, 1.0);
  const NccModel scaled = scale_model(tex(box).clone());
  const auto at_one = find_matches(scaled, scene, so);  // the search's scales default to 1:1
  ASSERT_EQ(at_one.size(), 1u);
  EXPECT_EQ(at_one[0].scale, 1.0);
  EXPECT_NEAR(at_one[0].x, plain[0].x, 0.01);
  EXPECT_NEAR(at_one[0].y, plain[0].y, 0.01);
  EXPECT_NEAR(at_one[0].score, plain[0].score, 0.01);
  so.scales = {1.04, 1.04};
  const auto fixed = find_matches(scaled, scene, so);
  ASSERT_EQ(fixed.size(), 1u);
  EXPECT_EQ(fixed[0].scale, 1.04);
  EXPECT_LT(fixed[0].score, at_one[0].score);  // the wrong scale scores lower
}

TEST(ScaleSearch, BadScalesThrow) {
  const cv::Mat img = image::random_texture({64, 64}, 6, 2.0);
  ModelOptions mo;
  for (const ScaleRange bad :
       {ScaleRange{1.1, 0.9}, ScaleRange{0.3, 1.0}, ScaleRange{1.0, 2.5}, ScaleRange{std::nan(""), 1.0}}) {
    mo.scales = bad;
    EXPECT_THROW(NccModel::create(img, {}, mo), InputError) << bad.min << ":" << bad.max;
  }
  mo.scales = {0.95, 1.05};
  const NccModel m = NccModel::create(img, {}, mo);
  SearchOptions so;
  so.scales = {0.9, 1.0};  // outside the model's range
  try {
    find_matches(m, image::random_texture({200, 200}, 7, 2.0), so);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scales"), std::string::npos) << e.what();
  }
  for (const char* text : {"", "abc", "1:", "1.2:1.1", "0.4:1", "1:3"})
    EXPECT_THROW(parse_scale_range(text), InputError) << text;
  const ScaleRange r = parse_scale_range("0.9:1.1");
  EXPECT_DOUBLE_EQ(r.min, 0.9);
  EXPECT_DOUBLE_EQ(r.max, 1.1);
  EXPECT_TRUE(parse_scale_range("1").is_one());
}

// The model file keeps the scale range (version 2); one without scales is
// written as version 1, as before.
TEST(ScaleSearch, ModelFileKeepsTheScaleRange) {
  const cv::Mat img = image::random_texture({80, 60}, 8, 2.0);
  const NccModel m = scale_model(img);
  const std::string bytes = m.serialize();
  EXPECT_NE(bytes.find("\"version\": 2"), std::string::npos) << bytes.substr(0, 200);
  const NccModel back = NccModel::deserialize(bytes);
  EXPECT_DOUBLE_EQ(back.options().scales.min, 0.9);
  EXPECT_DOUBLE_EQ(back.options().scales.max, 1.1);
  EXPECT_EQ(back.top_level(), m.top_level());
  const std::string plain = NccModel::create(img).serialize();
  EXPECT_NE(plain.find("\"version\": 1"), std::string::npos) << plain.substr(0, 200);
  EXPECT_EQ(plain.find("scale"), std::string::npos);
  EXPECT_TRUE(NccModel::deserialize(plain).options().scales.is_one());
}

}  // namespace
}  // namespace multiscope::match
