// The aravis: source against Aravis's in-process fake camera (interface
// "Fake", device Fake_1): the frames it is known to draw, the feature names it
// uses (ExposureTimeAbs, GainRaw), the counts, and the clear errors.
#include <arv.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "camera/fake_pattern.h"
#include "multiscope/camera/aravis_source.h"
#include "multiscope/camera/frame_source.h"
#include "multiscope/common/error.h"

namespace multiscope::camera {
namespace {

// Aravis keeps its interfaces for the process: enable the fake once, and
// release them at exit so that leak checkers see a clean end.
class AravisEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { arv_enable_interface("Fake"); }
  void TearDown() override { arv_shutdown(); }
};
const auto* const kEnvironment = ::testing::AddGlobalTestEnvironment(new AravisEnvironment);

using testing::fake_frame_id;

std::string input_error_of(const std::string& uri) {
  try {
    open_source(uri);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(AravisFake, Mono8FramesAreTheCamerasOwnPixelsInOrderWithItsTimestamps) {
  auto src = open_source("aravis:Fake_1?width=64&height=48&pixel_format=Mono8&exposure_us=10000&gain=0");
  EXPECT_EQ(src->describe(), "aravis:Fake_1?width=64&height=48&pixel_format=Mono8&exposure_us=10000&gain=0");
  std::vector<int> ids;
  double last_t = 0;
  for (uint64_t i = 0; i < 4; ++i) {
    const auto f = src->read();
    ASSERT_TRUE(f);
    ASSERT_EQ(f->image.type(), CV_8UC1);
    ASSERT_EQ(f->image.size(), cv::Size(64, 48));
    EXPECT_EQ(f->sequence, i);
    ids.push_back(fake_frame_id(f->image, 1.0, false));
    EXPECT_GT(ids.back(), 0) << "frame " << i << " is not the fake's ramp";
    // The fake stamps its frames with the wall clock, in ns.
    const double now_s = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    EXPECT_NEAR(f->timestamp_s, now_s, 60.0);
    EXPECT_GT(f->timestamp_s, last_t);
    last_t = f->timestamp_s;
  }
  // The ramp moves by one per frame id (modulo 255): the frames are successive.
  for (size_t i = 1; i < ids.size(); ++i) EXPECT_EQ((ids[i] - ids[0] + 255 * 300) % 255, int(i) % 255);
  const SourceStats s = src->stats();
  EXPECT_EQ(s.delivered, 4u);
  EXPECT_EQ(s.incomplete, 0u);
}

TEST(AravisFake, Mono16IsScaledToItsTopEightBits) {
  auto src = open_source("aravis:Fake_1?width=40&height=30&pixel_format=Mono16&exposure_us=10000&gain=0");
  EXPECT_EQ(src->info().pixel_format, "Mono16");
  const auto f = src->read();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->image.type(), CV_8UC1);
  EXPECT_GT(fake_frame_id(f->image, 1.0, true), 0) << "not the fake's 16-bit ramp shifted down by 8 bits";
}

TEST(AravisFake, ExposureAndGainReachTheCameraThroughItsOwnFeatureNames) {
  // The fake has ExposureTimeAbs and GainRaw, not ExposureTime and Gain.
  for (const auto& [uri, scale] : {std::pair{"aravis:Fake_1?width=32&height=8&exposure_us=100000&gain=0", 2.0},
                                   std::pair{"aravis:Fake_1?width=32&height=8&exposure_us=10000&gain=1", 2.0},
                                   std::pair{"aravis:Fake_1?width=32&height=8&exposure_us=1000&gain=2", 2.0},
                                   std::pair{"aravis:Fake_1?width=32&height=8&exposure_us=10000&gain=0", 1.0}}) {
    auto src = open_source(uri);
    const auto f = src->read();
    ASSERT_TRUE(f);
    EXPECT_GT(fake_frame_id(f->image, scale, false), 0) << uri << ": the frame does not show scale " << scale;
  }
  auto src = open_source("aravis:Fake_1?exposure_us=2500&gain=3");
  const SourceInfo i = src->info();
  EXPECT_EQ(i.kind, "aravis");
  EXPECT_EQ(i.id, "Fake_1");
  EXPECT_EQ(i.model, "Aravis Fake");
  ASSERT_TRUE(i.exposure_us && i.gain && i.exposure_us_range && i.gain_range);
  EXPECT_DOUBLE_EQ(*i.exposure_us, 2500);
  EXPECT_DOUBLE_EQ(*i.gain, 3);
  EXPECT_EQ(*i.exposure_us_range, std::make_pair(10.0, 10000000.0));
  EXPECT_EQ(*i.gain_range, std::make_pair(0.0, 10.0));
}

TEST(AravisFake, RegionAndFrameRateAreSetAndReported) {
  auto src = open_source("aravis:Fake_1?width=128&height=96&offset_x=16&offset_y=8&fps=50");
  const SourceInfo i = src->info();
  EXPECT_EQ(i.size_px, cv::Size(128, 96));
  EXPECT_NEAR(i.frame_rate_hz, 50.0, 0.01);
  EXPECT_EQ(src->read()->image.size(), cv::Size(128, 96));
}

TEST(AravisFake, BayerAndRgbBecomeGrey) {
  for (const char* format : {"BayerRG8", "BayerGR8", "BayerGB8", "BayerBG8", "RGB8"}) {
    auto src = open_source(std::string("aravis:Fake_1?width=64&height=32&pixel_format=") + format);
    const auto f = src->read();
    ASSERT_TRUE(f) << format;
    EXPECT_EQ(f->image.type(), CV_8UC1) << format;
    EXPECT_EQ(f->image.size(), cv::Size(64, 32)) << format;
    double lo = 0, hi = 0;
    cv::minMaxLoc(f->image, &lo, &hi);
    EXPECT_GT(hi - lo, 20) << format << ": a flat image from the fake's colour ramp";
  }
}

TEST(AravisFake, FramesTheReaderLeavesBehindAreCountedAsDropped) {
  // Two buffers and a reader that sleeps: the fake finds no free buffer for
  // most of its frames in that time.
  auto src = open_source("aravis:Fake_1?width=32&height=32&fps=200&buffers=2");
  ASSERT_TRUE(src->read());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(src->read());
  const SourceStats s = src->stats();
  EXPECT_EQ(s.delivered, 4u);
  EXPECT_GT(s.dropped, 0u);
  EXPECT_EQ(s.incomplete, 0u);
}

TEST(AravisFake, UnknownFeaturesNameTheFeatureAndTheCamera) {
  const std::string m = input_error_of("aravis:Fake_1?NoSuchFeature=1");
  EXPECT_NE(m.find("NoSuchFeature"), std::string::npos) << m;
  EXPECT_NE(m.find("aravis:Fake_1 (Aravis Fake)"), std::string::npos) << m;
  // A GenICam feature it has, set by name; and one it has with a value it refuses.
  EXPECT_EQ(open_source("aravis:Fake_1?BinningHorizontal=2&width=64")->info().size_px.width, 64);
  const std::string range = input_error_of("aravis:Fake_1?GainRaw=11");
  EXPECT_NE(range.find("GainRaw 11 is outside its range 0..10"), std::string::npos) << range;
  const std::string entry = input_error_of("aravis:Fake_1?TriggerSource=Line7");
  EXPECT_NE(entry.find("TriggerSource has no entry 'Line7'"), std::string::npos) << entry;
  const std::string command = input_error_of("aravis:Fake_1?AcquisitionStart=1");
  EXPECT_NE(command.find("is a command"), std::string::npos) << command;
}

TEST(AravisFake, ValuesOutsideTheCamerasRangesAreBadInput) {
  const std::string exposure = input_error_of("aravis:Fake_1?exposure_us=1");
  EXPECT_NE(exposure.find("ExposureTimeAbs 1 is outside its range 10..10000000"), std::string::npos) << exposure;
  const std::string gain = input_error_of("aravis:Fake_1?gain=2.5");
  EXPECT_NE(gain.find("GainRaw takes whole numbers"), std::string::npos) << gain;
  const std::string width = input_error_of("aravis:Fake_1?width=4096");
  EXPECT_NE(width.find("Width 4096 is outside its range"), std::string::npos) << width;
  const std::string format = input_error_of("aravis:Fake_1?pixel_format=YUV422_8");
  EXPECT_NE(format.find("multiscope converts Mono8"), std::string::npos) << format;
  const std::string packet = input_error_of("aravis:Fake_1?packet_size=1500");
  EXPECT_NE(packet.find("not a GigE Vision camera"), std::string::npos) << packet;
}

TEST(AravisFake, AnUnknownDeviceIdIsBadInput) {
  const std::string m = input_error_of("aravis:No-Such-Camera-42");
  EXPECT_NE(m.find("aravis:No-Such-Camera-42: no camera has this id"), std::string::npos) << m;
  EXPECT_NE(input_error_of("aravis:Fake_1?colour=blue").find("unknown option 'colour'"), std::string::npos);
}

}  // namespace
}  // namespace multiscope::camera
