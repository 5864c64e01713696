#include "multiscope/rig/rig_cameras.h"

#include "multiscope/common/error.h"

namespace multiscope::camera {

RigCameras::RigCameras(const rig::RigConfig& rig, const sim::Scene& scene) {
  int next_sim = 0;
  for (const auto& c : rig.cameras) {
    Camera cam;
    cam.name = c.name;
    if (c.source == "sim") {
      if (!sim_) {
        if (rig.simulator.empty())
          throw InputError("camera " + c.name + ": source \"sim\" but the rig " + rig.name + " names no simulator");
        sim_.emplace(sim::optics_preset(rig.simulator), scene);
      }
      if (next_sim >= sim_->camera_count())
        throw InputError("camera " + c.name + ": the simulator '" + rig.simulator + "' has only " +
                         std::to_string(sim_->camera_count()) + " cameras");
      cam.sim_index = next_sim++;
    } else {
      cam.source = open_source(c.source);
    }
    try {
      cam.pipeline = filter::Pipeline::parse(c.pipeline);
    } catch (const InputError& e) {
      throw InputError("camera " + c.name + ": pipeline: " + e.what());
    }
    cameras_.push_back(std::move(cam));
  }
  if (cameras_.empty()) throw InputError("rig " + rig.name + ": no cameras");
}

RigCapture RigCameras::capture(cv::Point2d stage_um, uint64_t frame_index) {
  RigCapture out;
  for (auto& c : cameras_) {
    cv::Mat raw;
    if (c.sim_index >= 0) {
      raw = sim_->render_view(c.sim_index, stage_um, frame_index);
    } else {
      std::optional<Frame> f = c.source->read();
      if (!f) throw InputError("camera " + c.name + ": " + c.source->describe() + " has no more frames");
      raw = f->image;
    }
    out.filtered.push_back(c.pipeline.apply(raw));
    out.raw.push_back(std::move(raw));
  }
  return out;
}

const RigCameras::Camera& RigCameras::at(int camera) const {
  if (camera < 0 || size_t(camera) >= cameras_.size())
    throw InputError("camera " + std::to_string(camera) + ": no such camera (the rig has " +
                     std::to_string(cameras_.size()) + ")");
  return cameras_[size_t(camera)];
}

void RigCameras::set_pipeline(int camera, const std::string& text) {
  const Camera& c = at(camera);
  filter::Pipeline p;
  try {
    p = filter::Pipeline::parse(text);
  } catch (const InputError& e) {
    throw InputError("camera " + c.name + ": pipeline: " + e.what());
  }
  cameras_[size_t(camera)].pipeline = std::move(p);
}

std::string RigCameras::pipeline(int camera) const { return at(camera).pipeline.text(); }

}  // namespace multiscope::camera
