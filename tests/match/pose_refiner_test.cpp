#include "multiscope/match/pose_refiner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace multiscope::match {
namespace {

// A smooth random texture, 8-bit, and the 81x81 model cut from it at (110, 110):
// the model's centre (40, 40) lies at (150, 150) of the scene, unturned.
struct Scene {
  cv::Mat image, model32;
};
Scene scene() {
  cv::Mat n(300, 300, CV_32F);
  cv::RNG rng(7);
  rng.fill(n, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(n, n, {0, 0}, 2.0);
  cv::normalize(n, n, 20, 235, cv::NORM_MINMAX);
  Scene s;
  n.convertTo(s.image, CV_8U);
  s.image(cv::Rect(110, 110, 81, 81)).convertTo(s.model32, CV_32F);
  return s;
}

RefineMotion turning(double give_up_r) {
  RefineMotion mo;
  mo.angle = true;
  mo.max_shift_px = 40;  // wide: only the give-up may stop a far start early
  mo.max_turn_deg = 30;
  mo.give_up_r = give_up_r;
  return mo;
}

TEST(PoseRefinerGiveUp, TheTruePoseIsNotGivenUp) {
  const Scene s = scene();
  const PoseRefiner ref(s.model32, cv::Mat(s.model32.size(), CV_8U, cv::Scalar(255)), 40, 40);
  bool gave_up = true;
  const auto p = ref.refine(s.image, Pose{150.4, 149.7, 1.0, 1.0}, turning(0.8), &gave_up);
  EXPECT_FALSE(gave_up);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x, 150.0, 0.02);
  EXPECT_NEAR(p->y, 150.0, 0.02);
  EXPECT_NEAR(p->angle_deg, 0.0, 0.05);
}

TEST(PoseRefinerGiveUp, AnUnrelatedPlaceIsGivenUpUnderTheBar) {
  const Scene s = scene();
  const PoseRefiner ref(s.model32, cv::Mat(s.model32.size(), CV_8U, cv::Scalar(255)), 40, 40);
  bool gave_up = false;
  EXPECT_FALSE(ref.refine(s.image, Pose{80.3, 215.6, 5.0, 1.0}, turning(0.8), &gave_up).has_value());
  EXPECT_TRUE(gave_up);
}

TEST(PoseRefinerGiveUp, WithoutABarNothingIsGivenUp) {
  const Scene s = scene();
  const PoseRefiner ref(s.model32, cv::Mat(s.model32.size(), CV_8U, cv::Scalar(255)), 40, 40);
  bool gave_up = true;
  ref.refine(s.image, Pose{80.3, 215.6, 5.0, 1.0}, turning(-2), &gave_up);
  EXPECT_FALSE(gave_up);
}

}  // namespace
}  // namespace multiscope::match
