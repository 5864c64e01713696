#pragma once
// The cameras of a rig as a vision process reads them, each through its own
// noise-exclusion pipeline: "sim" cameras are rendered by the built-in
// simulator at the stage position the caller gives (the simulated plate
// moves with the stage), the other sources (files, video, devices) are read
// as they come. A camera's pipeline can be replaced between frames (the GUI
// changes black/white references while the system runs).
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "multiscope/camera/frame_source.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/microscope.h"

namespace multiscope::camera {

struct RigCapture {
  std::vector<cv::Mat> raw;       // as the cameras gave them
  std::vector<cv::Mat> filtered;  // after each camera's pipeline: what tracking sees
};

class RigCameras {
 public:
  // `scene` is what the "sim" cameras see (the rig's simulator preset);
  // InputError when the rig has "sim" cameras but no simulator, or more
  // "sim" cameras than the simulator has, or a source cannot be opened.
  RigCameras(const rig::RigConfig& rig, const sim::Scene& scene);
  size_t count() const { return cameras_.size(); }
  // One frame per camera. InputError when a non-simulated source has ended.
  RigCapture capture(cv::Point2d stage_um, uint64_t frame_index);
  // InputError naming the camera, or the pipeline's step and argument; the
  // old pipeline stays when the text is bad.
  void set_pipeline(int camera, const std::string& text);
  std::string pipeline(int camera) const;
  // The simulator of the "sim" cameras (nullptr when none is simulated).
  const sim::MicroscopeSimulator* simulator() const { return sim_ ? &*sim_ : nullptr; }

 private:
  struct Camera {
    std::string name;
    int sim_index = -1;  // camera of the simulator, or -1 for a FrameSource
    std::unique_ptr<FrameSource> source;
    filter::Pipeline pipeline;
  };
  const Camera& at(int camera) const;
  std::optional<sim::MicroscopeSimulator> sim_;
  std::vector<Camera> cameras_;
};

}  // namespace multiscope::camera
