// The simulator's cameras as frame sources: the same bytes as a render at
// the position the provider gives, frame after frame, with the stage recorded.
#include "multiscope/sim/sim_camera.h"

#include <gtest/gtest.h>

#include "multiscope/common/error.h"

namespace multiscope::sim {
namespace {

TEST(SimCameraSource, RendersWhereTheProviderSaysWithConsecutiveFrameIndices) {
  const MicroscopeSimulator sim(optics_preset("realistic"), default_scene(3));
  stage::StagePosition at{120, -80, 15};
  const SimSources sources = camera_sources(
      sim, [&at] { return at; }, 7);
  auto low = sources(0), high = sources(2);
  for (uint64_t i = 0; i < 3; ++i) {
    const auto a = low->read(), b = high->read();
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->sequence, 7 + i);
    // The stage's z counts: the plate is 15 um lower than at z = 0.
    const cv::Point3d stage_um(at.x_um, at.y_um, at.z_um);
    EXPECT_EQ(cv::norm(a->image, sim.render_view(0, stage_um, 7 + i), cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(b->image, sim.render_view(2, stage_um, 7 + i), cv::NORM_INF), 0);
    EXPECT_GT(cv::norm(b->image, sim.render_view(2, {at.x_um, at.y_um}, 7 + i), cv::NORM_INF), 0);
    ASSERT_TRUE(a->stage_um);
    EXPECT_EQ(*a->stage_um, cv::Point3d(at.x_um, at.y_um, at.z_um));
    at.x_um += 50;  // the stage moved between frames
  }
  EXPECT_EQ(low->info().kind, "sim");
  EXPECT_EQ(low->info().size_px, cv::Size(640, 480));
  EXPECT_EQ(low->stats().delivered, 3u);
}

TEST(SimCameraSource, TheSceneProviderIsAskedEveryFrame) {
  const MicroscopeSimulator base(optics_preset("paper"), default_scene(1));
  MicroscopeSimulator scene = base;
  const SimSources sources = camera_sources([&scene] { return scene; }, [] { return stage::StagePosition{}; }, 1);
  auto src = sources(1);
  const cv::Mat before = src->read()->image;
  PlacedPart moved = base.scene().parts[0];
  moved.x_um += 300;
  scene = base.with_objects({moved}, std::nullopt);
  const cv::Mat after = src->read()->image;
  EXPECT_EQ(cv::norm(after, scene.render_view(1, {0, 0}, 2), cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(before, after, cv::NORM_L1), 0);
}

TEST(SimCameraSource, ACameraTheSimulatorDoesNotHaveIsBadInput) {
  const MicroscopeSimulator sim(optics_preset("paper"), default_scene(1));
  const SimSources sources = camera_sources(sim, [] { return stage::StagePosition{}; });
  EXPECT_THROW(sources(3), InputError);
  EXPECT_THROW(sources(-1), InputError);
}

}  // namespace
}  // namespace multiscope::sim
