#include "multiscope/camera/frame_source.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "multiscope/camera/camera_set.h"
#include "multiscope/camera/memory_source.h"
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

TEST(MemorySource, ReplaysItsFramesOnceOrInALoop) {
  const std::vector<cv::Mat> frames = {image::random_texture({16, 16}, 1), image::random_texture({16, 16}, 2)};
  MemorySource once(frames, "two");
  EXPECT_EQ(once.read()->image.data, frames[0].data);
  const auto second = once.read();
  EXPECT_EQ(second->sequence, 1u);
  EXPECT_DOUBLE_EQ(second->timestamp_s, 1.0 / 30);
  EXPECT_FALSE(once.read());
  EXPECT_EQ(once.stats().delivered, 2u);
  MemorySource loop(frames, "two", true);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(loop.read()->image.data, frames[size_t(i % 2)].data);
  EXPECT_EQ(loop.info().size_px, cv::Size(16, 16));
  EXPECT_THROW(MemorySource({}, "none"), InputError);
  EXPECT_THROW(MemorySource({cv::Mat(4, 4, CV_32F)}, "float"), InputError);
}

std::vector<CameraSet::Camera> two_cameras(size_t frames_a, size_t frames_b, const std::string& pipeline_b) {
  std::vector<cv::Mat> a, b;
  for (size_t i = 0; i < frames_a; ++i) a.push_back(image::random_texture({32, 32}, i + 1));
  for (size_t i = 0; i < frames_b; ++i) b.push_back(image::random_texture({32, 32}, i + 10));
  std::vector<CameraSet::Camera> cams;
  cams.push_back({"low", std::make_unique<MemorySource>(a, "a"), filter::Pipeline::parse("")});
  cams.push_back({"high", std::make_unique<MemorySource>(b, "b"), filter::Pipeline::parse(pipeline_b)});
  return cams;
}

TEST(CameraSet, ReadsEveryCameraInLockstepThroughItsPipelineUntilOneEnds) {
  CameraSet set(two_cameras(2, 3, "binarize:t=128"));
  EXPECT_EQ(set.count(), 2u);
  EXPECT_EQ(set.name(1), "high");
  const auto c = set.read();
  ASSERT_TRUE(c);
  ASSERT_EQ(c->raw.size(), 2u);
  ASSERT_EQ(c->filtered.size(), 2u);
  EXPECT_EQ(cv::norm(c->raw[0].image, c->filtered[0], cv::NORM_INF), 0);  // no pipeline: the frame itself
  EXPECT_GT(cv::norm(c->raw[1].image, c->filtered[1], cv::NORM_L1), 0);
  EXPECT_TRUE(set.read());
  EXPECT_FALSE(set.read());  // camera low had two frames
}

TEST(CameraSet, AnEndedSourceIsARuntimeFailureNamingTheCamera) {
  CameraSet set(two_cameras(3, 1, ""));
  set.capture();
  try {
    set.capture();
    FAIL() << "no failure";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find("camera high"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no more frames"), std::string::npos) << e.what();
  }
}

TEST(CameraSet, ABadPipelineIsRefusedAndTheOldOneStays) {
  CameraSet set(two_cameras(2, 2, "binarize:t=100"));
  try {
    set.set_pipeline(1, "binarize:t=banana");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera high: pipeline"), std::string::npos) << e.what();
  }
  EXPECT_EQ(set.pipeline(1), "binarize:t=100");
  EXPECT_THROW(set.set_pipeline(2, ""), InputError);
  set.set_pipeline(1, "");
  const auto c = set.read();
  EXPECT_EQ(cv::norm(c->raw[1].image, c->filtered[1], cv::NORM_INF), 0);
}

TEST(CameraSet, NoCamerasOrNoSourceIsBadInput) {
  EXPECT_THROW(CameraSet({}), InputError);
  std::vector<CameraSet::Camera> cams;
  cams.push_back({"low", nullptr, filter::Pipeline::parse("")});
  EXPECT_THROW(CameraSet(std::move(cams)), InputError);
}

}  // namespace
}  // namespace multiscope::camera
