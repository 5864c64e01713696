#include "multiscope/image/grey.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::image {
namespace {

TEST(Grey, SixteenBitScalesFullRangeToFullRange) {
  cv::Mat m16(1, 3, CV_16U);
  m16.at<uint16_t>(0) = 0, m16.at<uint16_t>(1) = 65535, m16.at<uint16_t>(2) = 257 * 100;
  const cv::Mat g = to_grey8(m16);
  EXPECT_EQ(g.at<uchar>(0), 0);
  EXPECT_EQ(g.at<uchar>(1), 255);
  EXPECT_EQ(g.at<uchar>(2), 100);
}

TEST(Grey, ColourUsesLumaWeights) {
  cv::Mat bgr(1, 1, CV_8UC3, cv::Scalar(0, 0, 255));  // pure red
  EXPECT_EQ(to_grey8(bgr).at<uchar>(0), 76);          // 0.299 * 255
}

TEST(Grey, RejectsEmptyAndOddTypes) {
  EXPECT_THROW(to_grey8(cv::Mat()), InputError);
  EXPECT_THROW(to_grey8(cv::Mat(2, 2, CV_8UC2)), InputError);
  EXPECT_THROW(to_grey8(cv::Mat(2, 2, CV_8SC1)), InputError);
}

TEST(Grey, ReadTellsMissingFromCorrupt) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string missing = (dir / "multiscope_no_such_file.png").string();
  try {
    read_grey8(missing);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
  }
  const std::string corrupt = (dir / "multiscope_corrupt.png").string();
  std::ofstream(corrupt) << "\x89PNG this is not a png";
  try {
    read_grey8(corrupt);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot decode"), std::string::npos);
  }
}

}  // namespace
}  // namespace multiscope::image
