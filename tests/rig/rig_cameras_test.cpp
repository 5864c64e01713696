// A rig's cameras, built in one place: sources from their URIs or the
// simulator's, each camera's pipeline from the config.
#include "multiscope/rig/rig_cameras.h"

#include <gtest/gtest.h>

#include "multiscope/camera/memory_source.h"
#include "multiscope/common/error.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/sim/sim_camera.h"

namespace multiscope::rig {
namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RigCameras, SimulatedCamerasGiveTheRenderThroughEachCamerasPipeline) {
  const RigConfig rig = rig_preset("realistic");
  const sim::MicroscopeSimulator sim(sim::optics_preset("realistic"), sim::default_scene(2));
  camera::CameraSet cams = open_rig_cameras(rig, sim::camera_sources(
                                                     sim, [] { return stage::StagePosition{}; }, 5));
  ASSERT_EQ(cams.count(), rig.cameras.size());
  const camera::CameraCapture c = cams.capture();
  const std::vector<cv::Mat> frames = sim.render({0, 0}, 5);
  for (size_t v = 0; v < rig.cameras.size(); ++v) {
    EXPECT_EQ(cams.name(int(v)), rig.cameras[v].name);
    EXPECT_EQ(cv::norm(c.raw[v].image, frames[v], cv::NORM_INF), 0) << v;
    const cv::Mat want = filter::Pipeline::parse(rig.cameras[v].pipeline).apply(frames[v]);
    EXPECT_EQ(cv::norm(c.filtered[v], want, cv::NORM_INF), 0) << v;
  }
}

TEST(RigCameras, SimulatedCamerasWithoutASimulatorAreBadInputNamingTheCamera) {
  const std::string m = message_of([] { open_rig_cameras(rig_preset("paper")); });
  EXPECT_NE(m.find("camera low"), std::string::npos) << m;
  EXPECT_NE(m.find("no simulator"), std::string::npos) << m;
}

TEST(RigCameras, FileSourcesAndBadPipelinesNameTheCamera) {
  RigConfig rig = rig_preset("paper");
  rig.cameras[1].source = "file:/no/such/dir/frame_%04d.png";
  const auto sim = sim::camera_sources(sim::MicroscopeSimulator(sim::optics_preset("paper"), sim::default_scene(1)),
                                       [] { return stage::StagePosition{}; });
  std::string m = message_of([&] { open_rig_cameras(rig, sim); });
  EXPECT_NE(m.find("camera mid"), std::string::npos) << m;
  EXPECT_NE(m.find("no first frame"), std::string::npos) << m;
  rig = rig_preset("paper");
  rig.cameras[2].pipeline = "open:banana";
  m = message_of([&] { open_rig_cameras(rig, sim); });
  EXPECT_NE(m.find("camera high: pipeline"), std::string::npos) << m;
}

TEST(RigCameras, GivenSourcesGetTheRigsNamesAndPipelines) {
  const RigConfig rig = rig_preset("realistic");
  std::vector<std::unique_ptr<camera::FrameSource>> sources;
  const cv::Mat grey(480, 640, CV_8UC1, cv::Scalar(90));
  for (size_t v = 0; v < rig.cameras.size(); ++v)
    sources.push_back(std::make_unique<camera::MemorySource>(std::vector<cv::Mat>{grey}, "grey"));
  camera::CameraSet cams = rig_cameras(rig, std::move(sources));
  EXPECT_EQ(cams.pipeline(0), filter::Pipeline::parse(rig.cameras[0].pipeline).text());
  EXPECT_EQ(cams.name(2), rig.cameras[2].name);
  std::vector<std::unique_ptr<camera::FrameSource>> one;
  one.push_back(std::make_unique<camera::MemorySource>(std::vector<cv::Mat>{grey}, "grey"));
  EXPECT_NE(message_of([&] { rig_cameras(rig, std::move(one)); }).find("1 sources for 3 cameras"), std::string::npos);
}

}  // namespace
}  // namespace multiscope::rig
