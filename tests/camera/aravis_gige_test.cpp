// The aravis: source over real GigE Vision on loopback, against Aravis's fake
// camera run as a process (arv-fake-gv-camera-0.8 -i 127.0.0.1): frames,
// triggers, packet size, lost packets, and the camera disappearing (killed)
// and coming back (started again), alone and in a CameraSet beside another
// camera. Waits are for behaviour, with generous deadlines; nothing is timed.
#include <arv.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "camera/fake_gige_camera.h"
#include "camera/fake_pattern.h"
#include "multiscope/camera/camera_set.h"
#include "multiscope/camera/frame_source.h"
#include "multiscope/camera/memory_source.h"
#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::camera {
namespace {

using namespace std::chrono_literals;
using testing::fake_frame_id;
using testing::FakeGigeCamera;
using testing::kFakeGigeId;

const std::string kUri = std::string("aravis:") + kFakeGigeId;

class AravisEnvironment : public ::testing::Environment {
 public:
  void TearDown() override { arv_shutdown(); }
};
const auto* const kEnvironment = ::testing::AddGlobalTestEnvironment(new AravisEnvironment);

class AravisGige : public ::testing::Test {
 protected:
  void SetUp() override { fake_.start(); }
  FakeGigeCamera fake_;
};

// The packet size the camera holds now, asked through Aravis directly.
guint camera_packet_size() {
  GError* e = nullptr;
  ArvCamera* c = arv_camera_new(kFakeGigeId, &e);
  if (!c) {
    g_clear_error(&e);
    return 0;
  }
  const guint size = arv_camera_gv_get_packet_size(c, nullptr);
  g_object_unref(c);
  return size;
}

TEST_F(AravisGige, FramesArriveWholeAndInOrder) {
  auto src = open_source(kUri + "?width=640&height=480&pixel_format=Mono8&exposure_us=10000&gain=0");
  const SourceInfo i = src->info();
  EXPECT_EQ(i.model, "Aravis Fake");
  EXPECT_EQ(i.size_px, cv::Size(640, 480));
  int last = -1;
  for (uint64_t n = 0; n < 10; ++n) {
    const auto f = src->read();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->sequence, n);
    const int id = fake_frame_id(f->image);
    EXPECT_GT(id, 0) << "frame " << n << " is not the fake's ramp";
    if (last > 0 && id > 0) {
      EXPECT_NE(id, last);
    }
    last = id;
  }
  EXPECT_EQ(src->stats().delivered, 10u);
}

TEST_F(AravisGige, APacketSizeALastClientLeftIsNotInherited) {
  open_source(kUri + "?width=64&height=64&packet_size=9000")->read();
  EXPECT_EQ(camera_packet_size(), 9000u);
  auto src = open_source(kUri + "?width=64&height=64");
  EXPECT_EQ(camera_packet_size(), 1500u);  // set, not taken over
  EXPECT_TRUE(src->read());
}

TEST_F(AravisGige, ASoftwareTriggerGivesOneFramePerReadAndDropsNone) {
  auto src = open_source(kUri + "?width=64&height=64&trigger=software&buffers=2&exposure_us=10000&gain=0");
  std::vector<int> ids;
  for (int n = 0; n < 4; ++n) {
    // A free-running camera would fill both buffers and drop frames here.
    std::this_thread::sleep_for(150ms);
    const auto f = src->read();
    ASSERT_TRUE(f);
    ids.push_back(fake_frame_id(f->image));
  }
  for (size_t n = 1; n < ids.size(); ++n) EXPECT_EQ((ids[n] - ids[n - 1] + 255) % 255, 1) << "frame " << n;
  EXPECT_EQ(src->stats().dropped, 0u);
}

TEST_F(AravisGige, Line0WithoutPulsesSaysSoAfterItsTimeout) {
  auto src = open_source(kUri + "?width=64&height=64&trigger=line0&timeout_s=0.5");
  try {
    src->read();
    FAIL() << "a frame without a trigger";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find("no trigger on Line0"), std::string::npos) << e.what();
  }
}

TEST_F(AravisGige, FeaturesThisCameraLacksAreNamed) {
  try {
    open_source(kUri + "?ExposureTime=100");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("aravis:Aravis-Fake-GV01 (Aravis Fake): the camera has no feature "
                                         "'ExposureTime'"),
              std::string::npos)
        << e.what();
  }
}

TEST(AravisGigeLossy, FramesWithLostPacketsAreCountedIncomplete) {
  FakeGigeCamera fake({"-r", "100"});  // the fake drops 10% of its packets, and resends none
  fake.start();
  // A 64x32 frame is four packets (leader, two of data, trailer): two in
  // three arrive whole; a lost leader loses the frame, a lost data packet
  // or trailer leaves it incomplete.
  auto src = open_source(kUri + "?width=64&height=32&timeout_s=5");
  for (int n = 0; n < 20; ++n) ASSERT_TRUE(src->read());
  EXPECT_GT(src->stats().incomplete, 0u);
}

TEST_F(AravisGige, ACameraThatDisappearsIsARuntimeFailure) {
  auto src = open_source(kUri + "?width=64&height=64&timeout_s=1");
  ASSERT_TRUE(src->read());
  fake_.kill();
  try {
    for (int n = 0; n < 1000; ++n) src->read();  // frames already on their way may still come
    FAIL() << "frames from a dead camera";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find("aravis:Aravis-Fake-GV01 (Aravis Fake): the camera does not answer"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(AravisGige, ACameraThatRestartedIsNoticedAsControlLost) {
  auto src = open_source(kUri + "?width=64&height=64&timeout_s=1");
  ASSERT_TRUE(src->read());
  fake_.kill();
  fake_.start();  // back at once, but it knows nothing of us
  try {
    for (int n = 0; n < 1000; ++n) src->read();
    FAIL() << "frames after the restart";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find("control of the camera was lost"), std::string::npos) << e.what();
  }
}

TEST_F(AravisGige, InACameraSetTheOthersKeepDeliveringAndTheCameraReconnects) {
  std::vector<CameraSet::Camera> cams;
  cams.push_back({"low",
                  std::make_unique<MemorySource>(std::vector<cv::Mat>{image::random_texture({32, 32}, 1)}, "low", true),
                  filter::Pipeline::parse("")});
  const std::string uri = kUri + "?width=64&height=64&timeout_s=1&exposure_us=10000&gain=0";
  cams.push_back({"gige", open_source(uri), filter::Pipeline::parse(""), [uri] { return open_source(uri); }});
  CameraSet set(std::move(cams), {0.2, 1.0});
  ASSERT_EQ(set.capture().live(), 2u);

  fake_.kill();
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  CameraCapture c;
  do {
    c = set.capture();
    ASSERT_TRUE(c.status[0].live);  // never held up by the other
    ASSERT_FALSE(c.raw[0].image.empty());
  } while (c.status[1].live && std::chrono::steady_clock::now() < deadline);
  ASSERT_FALSE(c.status[1].live) << "the killed camera was never reported";
  EXPECT_TRUE(c.status[1].changed);
  EXPECT_NE(c.status[1].error.find("camera gige: aravis:Aravis-Fake-GV01"), std::string::npos) << c.status[1].error;
  EXPECT_TRUE(c.raw[1].image.empty());

  // While it is away, attempts fail and say why; the others deliver.
  while (c.status[1].reopen_error.empty() && std::chrono::steady_clock::now() < deadline) {
    c = set.capture();
    ASSERT_TRUE(c.status[0].live);
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_NE(c.status[1].reopen_error.find("no camera has this id"), std::string::npos) << c.status[1].reopen_error;

  fake_.start();
  while (!c.status[1].live && std::chrono::steady_clock::now() < deadline) {
    c = set.capture();
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(c.status[1].live) << "never reconnected: " << c.status[1].reopen_error;
  EXPECT_EQ(c.status[1].reconnects, 1u);
  EXPECT_EQ(c.status[1].failures, 1u);
  EXPECT_GT(fake_frame_id(c.raw[1].image), 0) << "not the fake's frame after reconnecting";
  EXPECT_GT(fake_frame_id(set.capture().raw[1].image), 0);
}

}  // namespace
}  // namespace multiscope::camera
