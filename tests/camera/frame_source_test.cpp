#include "multiscope/camera/frame_source.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::camera {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("multiscope_camera_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string message_of(const std::string& spec) {
  try {
    open_source(spec);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(FrameSource, ImageSequenceReadsInOrderWithSequenceAndTime) {
  const fs::path d = temp_dir("seq");
  for (int i = 0; i < 3; ++i)
    cv::imwrite((d / cv::format("f_%03d.png", i)).string(), image::random_texture({64, 48}, uint64_t(i + 1)));
  auto src = open_source("file:" + (d / "f_%03d.png").string(), 10.0);
  for (int i = 0; i < 3; ++i) {
    auto f = src->read();
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(f->sequence, uint64_t(i));
    EXPECT_DOUBLE_EQ(f->timestamp_s, i / 10.0);
    EXPECT_EQ(cv::norm(f->image, image::random_texture({64, 48}, uint64_t(i + 1)), cv::NORM_INF), 0.0);
  }
  EXPECT_FALSE(src->read().has_value());
  fs::remove_all(d);
}

TEST(FrameSource, SingleFileIsOneFrame) {
  const fs::path d = temp_dir("one");
  cv::imwrite((d / "a.png").string(), image::random_texture({32, 32}, 3));
  auto src = open_source("file:" + (d / "a.png").string());
  EXPECT_TRUE(src->read().has_value());
  EXPECT_FALSE(src->read().has_value());
  fs::remove_all(d);
}

TEST(FrameSource, CorruptFrameIsAnError) {
  const fs::path d = temp_dir("bad");
  std::ofstream(d / "f_0.png") << "not a png";
  auto src = open_source("file:" + (d / "f_%d.png").string());
  EXPECT_THROW(src->read(), InputError);
  fs::remove_all(d);
}

TEST(FrameSource, VideoFileRoundTrip) {
  const fs::path d = temp_dir("video");
  const std::string path = (d / "v.avi").string();
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48), false);
  if (!w.isOpened()) GTEST_SKIP() << "this OpenCV build cannot write MJPG video";
  for (int i = 0; i < 5; ++i) w.write(image::random_texture({64, 48}, uint64_t(i + 7)));
  w.release();
  auto src = open_source("video:" + path);
  int n = 0;
  while (auto f = src->read()) {
    EXPECT_EQ(f->image.type(), CV_8UC1);
    EXPECT_EQ(f->sequence, uint64_t(n));
    ++n;
  }
  EXPECT_EQ(n, 5);
  fs::remove_all(d);
}

TEST(FrameSource, MissingFilesAndDevicesAreClearErrors) {
  EXPECT_NE(message_of("file:/no/such/frame.png").find("no such file"), std::string::npos);
  EXPECT_NE(message_of("file:/no/such/f_%04d.png").find("no first frame"), std::string::npos);
  EXPECT_NE(message_of("video:/no/such/v.avi").find("no such file"), std::string::npos);
  EXPECT_NE(message_of("device:63").find("no such device"), std::string::npos);
  EXPECT_NE(message_of("device:abc").find("device:N"), std::string::npos);
  EXPECT_NE(message_of("usb:0").find("unknown source"), std::string::npos);
}

TEST(FrameSource, IndependentCamerasReadInLockstepUntilOneEnds) {
  const fs::path d = temp_dir("rig");
  for (int i = 0; i < 2; ++i) cv::imwrite((d / cv::format("a_%d.png", i)).string(), image::random_texture({32, 32}, 1));
  for (int i = 0; i < 3; ++i) cv::imwrite((d / cv::format("b_%d.png", i)).string(), image::random_texture({32, 32}, 2));
  std::vector<std::unique_ptr<FrameSource>> v;
  v.push_back(open_source("file:" + (d / "a_%d.png").string()));
  v.push_back(open_source("file:" + (d / "b_%d.png").string()));
  IndependentCameras rig(std::move(v));
  EXPECT_EQ(rig.cameras(), 2u);
  EXPECT_TRUE(rig.read().has_value());
  EXPECT_TRUE(rig.read().has_value());
  EXPECT_FALSE(rig.read().has_value());
  fs::remove_all(d);
}

}  // namespace
}  // namespace multiscope::camera
