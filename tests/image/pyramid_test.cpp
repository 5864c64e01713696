#include "multiscope/image/pyramid.h"

#include <gtest/gtest.h>

namespace multiscope::image {
namespace {

TEST(Pyramid, LevelCoordinatesRoundTrip) {
  for (int l = 0; l < 6; ++l)
    for (double x : {-3.0, 0.0, 12.25, 511.0}) EXPECT_NEAR(to_level0(from_level0(x, l), l), x, 1e-12);
  // Level-1 pixel 0 covers level-0 pixels 0 and 1: its centre is 0.5.
  EXPECT_DOUBLE_EQ(to_level0(0, 1), 0.5);
  EXPECT_DOUBLE_EQ(to_level0(0, 2), 1.5);
}

TEST(Pyramid, BoxHalveIsTheRoundedMeanAndDropsOddEdges) {
  cv::Mat m = (cv::Mat_<uchar>(3, 5) << 0, 2, 10, 20, 99, 4, 6, 30, 40, 99, 99, 99, 99, 99, 99);
  cv::Mat h;
  box_halve(m, h);
  ASSERT_EQ(h.size(), cv::Size(2, 1));
  EXPECT_EQ(h.at<uchar>(0, 0), 3);
  EXPECT_EQ(h.at<uchar>(0, 1), 25);
}

TEST(Pyramid, MaskedHalveIgnoresMaskedPixels) {
  cv::Mat v = (cv::Mat_<float>(2, 2) << 10, 1000, 20, 1000);
  cv::Mat m = (cv::Mat_<uchar>(2, 2) << 255, 0, 255, 0);
  cv::Mat hv, hm;
  masked_box_halve(v, m, hv, hm);
  EXPECT_FLOAT_EQ(hv.at<float>(0, 0), 15.f);
  EXPECT_EQ(hm.at<uchar>(0, 0), 255);
}

}  // namespace
}  // namespace multiscope::image
