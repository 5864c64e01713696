#include "multiscope/camera/pixel_format.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::camera {
namespace {

TEST(PixelFormat, Mono8IsACopyOfThePixels) {
  cv::Mat in(3, 4, CV_8UC1);
  cv::randu(in, 0, 256);
  const cv::Mat out = grey8_from_pixels("Mono8", in.data, in.total(), in.size());
  EXPECT_EQ(cv::norm(in, out, cv::NORM_INF), 0);
  EXPECT_NE(out.data, in.data);
}

TEST(PixelFormat, DeeperMonoIsShiftedToItsTopEightBits) {
  // Little-endian 16-bit containers.
  const uint16_t mono16[] = {0x0000, 0x00FF, 0x0100, 0x1234, 0xFFFF, 0x8000};
  const cv::Mat a = grey8_from_pixels("Mono16", mono16, sizeof mono16, {6, 1});
  EXPECT_EQ(std::vector<uint8_t>(a.begin<uint8_t>(), a.end<uint8_t>()),
            (std::vector<uint8_t>{0x00, 0x00, 0x01, 0x12, 0xFF, 0x80}));
  const uint16_t mono12[] = {0x0FFF, 0x0800, 0x000F, 0x0010};
  const cv::Mat b = grey8_from_pixels("Mono12", mono12, sizeof mono12, {2, 2});
  EXPECT_EQ(std::vector<uint8_t>(b.begin<uint8_t>(), b.end<uint8_t>()), (std::vector<uint8_t>{255, 128, 0, 1}));
  // Bits above the format's depth saturate instead of wrapping.
  const uint16_t mono10[] = {1023, 512, 0x0400, 0xFFFF};
  const cv::Mat c = grey8_from_pixels("Mono10", mono10, sizeof mono10, {4, 1});
  EXPECT_EQ(std::vector<uint8_t>(c.begin<uint8_t>(), c.end<uint8_t>()), (std::vector<uint8_t>{255, 128, 255, 255}));
}

TEST(PixelFormat, RowPaddingIsSkipped) {
  const uint8_t padded[] = {1, 2, 3, 99, 99, 4, 5, 6};  // two rows of three, two bytes of padding between
  const cv::Mat m = grey8_from_pixels("Mono8", padded, sizeof padded, {3, 2}, 2);
  EXPECT_EQ(std::vector<uint8_t>(m.begin<uint8_t>(), m.end<uint8_t>()), (std::vector<uint8_t>{1, 2, 3, 4, 5, 6}));
}

// A colour image whose red and blue differ everywhere, mosaiced as the
// GenICam pattern names it (its first row's first two pixels).
cv::Mat mosaic(const cv::Mat& rgb, const std::string& pattern) {
  cv::Mat out(rgb.size(), CV_8UC1);
  auto channel = [](char c) { return c == 'R' ? 0 : c == 'G' ? 1 : 2; };
  // Row 0: pattern[0] pattern[1]; row 1: the other two of the 2x2 block.
  const std::string second = pattern == "RG" ? "GB" : pattern == "GR" ? "BG" : pattern == "GB" ? "RG" : "GR";
  for (int y = 0; y < rgb.rows; ++y)
    for (int x = 0; x < rgb.cols; ++x) {
      const std::string& row = y % 2 == 0 ? pattern : second;
      out.at<uint8_t>(y, x) = rgb.at<cv::Vec3b>(y, x)[channel(row[size_t(x % 2)])];
    }
  return out;
}

double interior_error(const cv::Mat& a, const cv::Mat& b) {
  const cv::Rect inner(4, 4, a.cols - 8, a.rows - 8);
  return cv::norm(a(inner), b(inner), cv::NORM_L1) / double(inner.area());
}

TEST(PixelFormat, BayerPatternsAreDemosaicedAsGenICamNamesThem) {
  cv::Mat rgb(48, 64, CV_8UC3);
  for (int y = 0; y < rgb.rows; ++y)
    for (int x = 0; x < rgb.cols; ++x) {
      const int r = 30 + 3 * x;
      rgb.at<cv::Vec3b>(y, x) = {uint8_t(r), uint8_t(100 + y), uint8_t(255 - r)};
    }
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  // Red and blue swapped: what a pattern read the wrong way round gives.
  const std::map<std::string, std::string> swapped = {{"RG", "BG"}, {"BG", "RG"}, {"GR", "GB"}, {"GB", "GR"}};
  for (const auto& [pattern, other] : swapped) {
    const cv::Mat raw = mosaic(rgb, pattern);
    const cv::Mat right = grey8_from_pixels("Bayer" + pattern + "8", raw.data, raw.total(), raw.size());
    const cv::Mat wrong = grey8_from_pixels("Bayer" + other + "8", raw.data, raw.total(), raw.size());
    EXPECT_LT(interior_error(right, grey), 3.0) << pattern;
    EXPECT_GT(interior_error(wrong, grey), 10.0) << pattern << " read as " << other;
  }
}

TEST(PixelFormat, RgbAndBgrAreTurnedToGrey) {
  cv::Mat rgb(5, 7, CV_8UC3);
  cv::randu(rgb, 0, 256);
  cv::Mat want;
  cv::cvtColor(rgb, want, cv::COLOR_RGB2GRAY);
  EXPECT_EQ(cv::norm(grey8_from_pixels("RGB8", rgb.data, rgb.total() * 3, rgb.size()), want, cv::NORM_INF), 0);
  cv::cvtColor(rgb, want, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(grey8_from_pixels("BGR8", rgb.data, rgb.total() * 3, rgb.size()), want, cv::NORM_INF), 0);
}

TEST(PixelFormat, UnsupportedFormatsAndShortFramesAreErrors) {
  const uint8_t few[10] = {};
  EXPECT_THROW(grey8_from_pixels("YUV422_8", few, sizeof few, {2, 2}), InputError);
  try {
    grey8_from_pixels("Mono16", few, sizeof few, {4, 2});
    FAIL() << "a short frame was accepted";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find("needs 16 bytes, the device sent 10"), std::string::npos) << e.what();
  }
  EXPECT_THROW(grey8_from_pixels("Mono8", nullptr, 0, {2, 2}), RuntimeFailure);
  EXPECT_EQ(frame_bytes("RGB8", {4, 3}), 36u);
  EXPECT_EQ(frame_bytes("Nope", {4, 3}), 0u);
  EXPECT_TRUE(is_grey8_convertible("BayerGB8"));
  EXPECT_FALSE(is_grey8_convertible("BayerGB12"));
}

}  // namespace
}  // namespace multiscope::camera
