#pragma once
// A rig's cameras as the vision reads them: each a named frame source with
// its own noise-exclusion pipeline, read together one frame per camera. A
// camera's pipeline can be replaced between frames (the GUI changes the
// black/white references while the system runs). rig::open_rig_cameras
// builds one from a rig's config; this class knows no rig and no simulator.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "multiscope/camera/frame_source.h"
#include "multiscope/filter/pipeline.h"

namespace multiscope::camera {

struct CameraCapture {
  std::vector<Frame> raw;         // as the sources gave them, with sequence, time and stage
  std::vector<cv::Mat> filtered;  // after each camera's pipeline: what tracking sees
};

class CameraSet {
 public:
  struct Camera {
    std::string name;
    std::unique_ptr<FrameSource> source;
    filter::Pipeline pipeline;
  };
  // InputError when there is no camera or one has no source.
  explicit CameraSet(std::vector<Camera> cameras);

  size_t count() const { return cameras_.size(); }
  const std::string& name(int camera) const { return at(camera).name; }
  const FrameSource& source(int camera) const { return *at(camera).source; }

  // One frame per camera, each through its pipeline; nothing once any
  // camera's source has ended. Errors as FrameSource::read, naming the camera.
  std::optional<CameraCapture> read();
  // As read(), but a source that has ended is a RuntimeFailure naming it.
  CameraCapture capture();

  // InputError naming the camera, or the pipeline's step and argument; the
  // old pipeline stays when the text is bad.
  void set_pipeline(int camera, const std::string& text);
  std::string pipeline(int camera) const { return at(camera).pipeline.text(); }

 private:
  const Camera& at(int camera) const;
  std::vector<Camera> cameras_;
  std::string ended_;  // the camera whose source ended, for capture()'s message
};

}  // namespace multiscope::camera
