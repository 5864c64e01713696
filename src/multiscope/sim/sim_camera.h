#pragma once
// The simulator's cameras as frame sources: camera i renders the scene where
// a provider says the stage is, at frame indices first_frame, first_frame+1,
// ... (one per read: cameras read together stay on the same index, so a
// frame is the same bytes as MicroscopeSimulator::render gives). The stage's
// x, y and z all count (z focuses); each frame records the stage position it
// was rendered at.
#include <functional>

#include "multiscope/camera/camera_set.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/stage/stage.h"

namespace multiscope::sim {

// The scene to render at the next frame (a simulator is cheap to copy): a
// fixed one, or one that changes as parts and the gripper move.
using SceneFn = std::function<MicroscopeSimulator()>;

class SimCameraSource : public camera::FrameSource {
 public:
  // InputError when `camera` is not one of the simulator's.
  SimCameraSource(SceneFn scene, int camera, stage::StagePositionFn stage, uint64_t first_frame = 0,
                  double frames_per_s = 30.0);
  std::optional<camera::Frame> read() override;
  std::string describe() const override { return "sim:" + std::to_string(camera_); }
  camera::SourceInfo info() const override;
  camera::SourceStats stats() const override { return {delivered_, 0, 0}; }

 private:
  SceneFn scene_;
  int camera_;
  stage::StagePositionFn stage_;
  uint64_t next_;
  double fps_;
  uint64_t delivered_ = 0;
  cv::Size size_px_;
};

// What rig::open_rig_cameras needs for a rig's "sim" cameras: the k-th of
// them (in rig order) is the simulator's camera k. InputError past the
// simulator's cameras.
using SimSources = std::function<std::unique_ptr<camera::FrameSource>(int k)>;
SimSources camera_sources(SceneFn scene, stage::StagePositionFn stage, uint64_t first_frame = 0);
SimSources camera_sources(MicroscopeSimulator simulator, stage::StagePositionFn stage, uint64_t first_frame = 0);

}  // namespace multiscope::sim
