#include "multiscope/sim/sim_camera.h"

#include "multiscope/common/error.h"

namespace multiscope::sim {

SimCameraSource::SimCameraSource(SceneFn scene, int camera, stage::StagePositionFn stage, uint64_t first_frame,
                                 double frames_per_s)
    : scene_(std::move(scene)), camera_(camera), stage_(std::move(stage)), next_(first_frame), fps_(frames_per_s) {
  if (!scene_ || !stage_) throw InputError("sim camera: no scene or no stage position");
  const MicroscopeSimulator s = scene_();
  if (camera_ < 0 || camera_ >= s.camera_count())
    throw InputError("sim camera " + std::to_string(camera_) + ": the simulator has " +
                     std::to_string(s.camera_count()) + " cameras");
  size_px_ = s.optics().cameras[size_t(camera_)].truth.size_px;
  if (!(fps_ > 0)) throw InputError("sim camera: frame rate must be positive");
}

std::optional<camera::Frame> SimCameraSource::read() {
  const stage::StagePosition at = stage_();
  camera::Frame f;
  f.image = scene_().render_view(camera_, cv::Point3d(at.x_um, at.y_um, at.z_um), next_);
  f.sequence = next_;
  f.timestamp_s = double(next_) / fps_;
  f.stage_um = cv::Point3d(at.x_um, at.y_um, at.z_um);
  ++next_;
  ++delivered_;
  return f;
}

camera::SourceInfo SimCameraSource::info() const {
  camera::SourceInfo i;
  i.kind = "sim";
  i.id = std::to_string(camera_);
  i.size_px = size_px_;
  i.pixel_format = "Mono8";
  i.frame_rate_hz = fps_;
  return i;
}

SimSources camera_sources(SceneFn scene, stage::StagePositionFn stage, uint64_t first_frame) {
  return [scene = std::move(scene), stage = std::move(stage), first_frame](int k) {
    return std::make_unique<SimCameraSource>(scene, k, stage, first_frame);
  };
}

SimSources camera_sources(MicroscopeSimulator simulator, stage::StagePositionFn stage, uint64_t first_frame) {
  return camera_sources([simulator = std::move(simulator)] { return simulator; }, std::move(stage), first_frame);
}

}  // namespace multiscope::sim
