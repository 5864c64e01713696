#pragma once
// The microscope simulator: what N cameras on one viewpoint see of a scene,
// each at its own magnification, for a stage position and a frame index.
//
//   sim::MicroscopeSimulator sim(sim::optics_preset("realistic"), scene);
//   std::vector<cv::Mat> frames = sim.render({250, -100}, frame_index);  // CV_8UC1 each
//   sim::FrameTruth truth = sim.truth({250, -100}, frame_index);
//   frames = sim.render({250, -100, 300}, frame_index);  // stage z 300 um: the plate 300 um lower
//
// The stage's x, y move the plate under the optics; its z moves the plate
// (+z down, away from the objectives) under focal planes fixed to the optics,
// so every surface on the plate is blurred by its own distance to each
// view's focal plane. A position without z is z = 0.
// Construction does the slow work once (the plate texture, a per-camera cache
// of it, the sensor maps); rendering is const, keeps no state and may run
// from several threads at once. Noise is seeded from (scene seed, frame index,
// camera), so a frame is the same bytes whatever was rendered before it.
// The simulator is immutable and cheap to copy (shared internals); to move
// parts or the gripper between frames, make a new one with with_objects(),
// which keeps the plate and sensor and only rebuilds the object outlines.
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "multiscope/sim/optics.h"
#include "multiscope/sim/scene.h"
#include "multiscope/sim/truth.h"

namespace multiscope::sim {

// Which effects a render applies; all on by default. Turning off
// `sensor` and `photometry` gives the ideal image of the optics.
struct RenderOptions {
  bool defocus = true;     // depth-of-field blur of parts, gripper and (if out of focus) plate
  bool photometry = true;  // gain, offset, vignetting, periodic noise
  bool sensor = true;      // read and shot noise
};

class MicroscopeSimulator {
 public:
  // Validates both (InputError naming the bad value).
  MicroscopeSimulator(OpticsPreset optics, Scene scene);

  // The same optics and plate with other parts and gripper (validated).
  MicroscopeSimulator with_objects(std::vector<PlacedPart> parts, std::optional<Gripper> gripper) const;

  // One CV_8UC1 frame per camera, in camera order; stage_um is (x, y, z).
  std::vector<cv::Mat> render(cv::Point3d stage_um, uint64_t frame_index, const RenderOptions& opt = {}) const;
  cv::Mat render_view(int camera, cv::Point3d stage_um, uint64_t frame_index, const RenderOptions& opt = {}) const;
  // The radiance the camera's optics deliver (CV_32FC1, grey levels, not
  // quantised): plate, parts, gripper and defocus, without photometry or noise.
  cv::Mat render_ideal(int camera, cv::Point3d stage_um, bool defocus = true) const;
  FrameTruth truth(cv::Point3d stage_um, uint64_t frame_index = 0) const;

  // The same with the stage's z at 0.
  std::vector<cv::Mat> render(cv::Point2d stage_um, uint64_t frame_index, const RenderOptions& opt = {}) const {
    return render(cv::Point3d(stage_um.x, stage_um.y, 0), frame_index, opt);
  }
  cv::Mat render_view(int camera, cv::Point2d stage_um, uint64_t frame_index, const RenderOptions& opt = {}) const {
    return render_view(camera, cv::Point3d(stage_um.x, stage_um.y, 0), frame_index, opt);
  }
  cv::Mat render_ideal(int camera, cv::Point2d stage_um, bool defocus = true) const {
    return render_ideal(camera, cv::Point3d(stage_um.x, stage_um.y, 0), defocus);
  }
  FrameTruth truth(cv::Point2d stage_um, uint64_t frame_index = 0) const {
    return truth(cv::Point3d(stage_um.x, stage_um.y, 0), frame_index);
  }

  const OpticsPreset& optics() const;
  const Scene& scene() const;
  int camera_count() const;
  std::vector<geometry::ViewGeometry> true_views() const;

 private:
  struct Impl;
  explicit MicroscopeSimulator(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

}  // namespace multiscope::sim
