// CameraSet with cameras that can be reopened: one camera failing takes only
// that camera down, is reported, and comes back through its reopen function
// with backoff. The sources here are in memory and fail on command (this
// tests the set, not a driver: the Aravis source's own failures are in
// aravis_gige_test.cpp, against the real fake GigE Vision camera).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "multiscope/camera/camera_set.h"
#include "multiscope/camera/memory_source.h"
#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::camera {
namespace {

using namespace std::chrono_literals;

// What a test controls about the flaky camera, shared with its reopen function.
struct Device {
  std::atomic<bool> present{true};
  std::atomic<int> opens{0}, attempts{0};
};

// Delivers frames until the device goes away, then fails as a device does.
class FlakySource : public FrameSource {
 public:
  explicit FlakySource(std::shared_ptr<Device> d) : d_(std::move(d)) {}
  std::optional<Frame> read() override {
    if (!d_->present) throw RuntimeFailure("flaky: the camera does not answer");
    Frame f;
    f.image = cv::Mat(8, 8, CV_8UC1, cv::Scalar(100));
    f.sequence = n_++;
    return f;
  }
  std::string describe() const override { return "flaky"; }
  SourceStats stats() const override { return {n_, 1, 2}; }

 private:
  std::shared_ptr<Device> d_;
  uint64_t n_ = 0;
};

ReopenFn reopener(std::shared_ptr<Device> d) {
  return [d]() -> std::unique_ptr<FrameSource> {
    ++d->attempts;
    if (!d->present) throw InputError("flaky: no camera has this id");
    ++d->opens;
    return std::make_unique<FlakySource>(d);
  };
}

std::vector<CameraSet::Camera> rig(std::shared_ptr<Device> flaky, bool reconnect) {
  std::vector<CameraSet::Camera> cams;
  cams.push_back({"low",
                  std::make_unique<MemorySource>(std::vector<cv::Mat>{image::random_texture({16, 16}, 1)}, "low", true),
                  filter::Pipeline::parse("")});
  cams.push_back({"high", std::make_unique<FlakySource>(flaky), filter::Pipeline::parse(""),
                  reconnect ? reopener(flaky) : ReopenFn{}});
  return cams;
}

// Reads until `done` holds for a capture, up to a generous deadline (the
// machine may be loaded: this waits for behaviour, it does not time it).
CameraCapture read_until(CameraSet& set, const std::function<bool(const CameraCapture&)>& done) {
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  for (;;) {
    CameraCapture c = set.capture();
    if (done(c) || std::chrono::steady_clock::now() > deadline) return c;
    std::this_thread::sleep_for(5ms);
  }
}

TEST(CameraSetReconnect, WithoutAReopenFunctionAFailureEndsTheCaptureAsBefore) {
  auto d = std::make_shared<Device>();
  CameraSet set(rig(d, false));
  EXPECT_EQ(set.capture().live(), 2u);
  d->present = false;
  try {
    set.capture();
    FAIL() << "no failure";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find("camera high: flaky: the camera does not answer"), std::string::npos);
  }
}

TEST(CameraSetReconnect, AFailedCameraIsReportedWhileTheOthersDeliverAndComesBack) {
  auto d = std::make_shared<Device>();
  CameraSet set(rig(d, true), {0.01, 0.05});
  CameraCapture c = set.capture();
  ASSERT_EQ(c.status.size(), 2u);
  EXPECT_TRUE(c.status[1].live);
  EXPECT_FALSE(c.status[1].changed);

  d->present = false;
  c = set.capture();
  EXPECT_TRUE(c.status[0].live);
  EXPECT_FALSE(c.raw[0].image.empty());  // the other camera keeps delivering
  EXPECT_FALSE(c.status[1].live);
  EXPECT_TRUE(c.status[1].changed);
  EXPECT_EQ(c.status[1].error, "camera high: flaky: the camera does not answer");
  EXPECT_EQ(c.status[1].failures, 1u);
  EXPECT_TRUE(c.raw[1].image.empty());  // no stale frame in its place
  EXPECT_TRUE(c.filtered[1].empty());
  EXPECT_EQ(c.live(), 1u);
  EXPECT_THROW(set.source(1), RuntimeFailure);
  EXPECT_EQ(set.status(1).error, c.status[1].error);

  // Still away: attempts fail, are reported, and are retried.
  c = read_until(set, [&](const CameraCapture&) { return d->attempts >= 2; });
  EXPECT_GE(d->attempts.load(), 2);
  c = set.capture();
  EXPECT_FALSE(c.status[1].live);
  EXPECT_FALSE(c.status[1].changed);
  EXPECT_NE(c.status[1].reopen_error.find("no camera has this id"), std::string::npos) << c.status[1].reopen_error;
  EXPECT_GT(c.status[1].down_s, 0);

  d->present = true;
  c = read_until(set, [](const CameraCapture& x) { return x.status[1].live; });
  ASSERT_TRUE(c.status[1].live) << c.status[1].error << " / " << c.status[1].reopen_error;
  EXPECT_TRUE(c.status[1].changed);
  EXPECT_EQ(c.status[1].reconnects, 1u);
  EXPECT_TRUE(c.status[1].error.empty());
  EXPECT_FALSE(c.raw[1].image.empty());
  EXPECT_EQ(c.raw[1].sequence, 0u);  // a new opening counts from 0 again
  // Counts over both openings: the first one's and the new one's.
  EXPECT_EQ(c.status[1].stats.delivered, 2u);  // one before the failure, one after
  EXPECT_EQ(c.status[1].stats.dropped, 2u);
  EXPECT_EQ(d->opens.load(), 1);
  EXPECT_FALSE(set.capture().status[1].changed);
}

TEST(CameraSetReconnect, BackoffDoublesUpToItsLongestDelay) {
  auto d = std::make_shared<Device>();
  CameraSet set(rig(d, true), {0.02, 0.08});
  d->present = false;
  const auto t0 = std::chrono::steady_clock::now();
  set.capture();
  // However often the set is read, attempts wait 0.02, 0.04, 0.08, 0.08 s
  // after the failure and after each other: five take at least 0.3 s.
  while (d->attempts < 5 && std::chrono::steady_clock::now() - t0 < 30s) set.capture();
  ASSERT_GE(d->attempts.load(), 5);
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.29);
}

TEST(CameraSetReconnect, ACameraMayStartDownAndIsOpenedWhenItAppears) {
  auto d = std::make_shared<Device>();
  d->present = false;
  std::vector<CameraSet::Camera> cams = rig(d, true);
  cams[1].source.reset();
  CameraSet set(std::move(cams), {0.01, 0.02});
  EXPECT_FALSE(set.status(1).live);
  EXPECT_EQ(set.status(1).error, "camera high: not opened yet");
  CameraCapture c = set.capture();
  EXPECT_EQ(c.live(), 1u);
  d->present = true;
  c = read_until(set, [](const CameraCapture& x) { return x.status[1].live; });
  EXPECT_TRUE(c.status[1].live);
}

TEST(CameraSetReconnect, BadPoliciesAreBadInput) {
  auto d = std::make_shared<Device>();
  EXPECT_THROW(CameraSet(rig(d, true), {0, 1}), InputError);
  EXPECT_THROW(CameraSet(rig(d, true), {2, 1}), InputError);
}

}  // namespace
}  // namespace multiscope::camera
