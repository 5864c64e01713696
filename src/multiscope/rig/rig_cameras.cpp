#include "multiscope/rig/rig_cameras.h"

#include "multiscope/common/error.h"

namespace multiscope::rig {

namespace {
filter::Pipeline camera_pipeline(const CameraConfig& c) {
  try {
    return filter::Pipeline::parse(c.pipeline);
  } catch (const InputError& e) {
    throw InputError("camera " + c.name + ": pipeline: " + e.what());
  }
}
}  // namespace

camera::CameraSet rig_cameras(const RigConfig& rig, std::vector<std::unique_ptr<camera::FrameSource>> sources) {
  if (rig.cameras.empty()) throw InputError("rig " + rig.name + ": no cameras");
  if (sources.size() != rig.cameras.size())
    throw InputError("rig " + rig.name + ": " + std::to_string(sources.size()) + " sources for " +
                     std::to_string(rig.cameras.size()) + " cameras");
  std::vector<camera::CameraSet::Camera> cams;
  for (size_t i = 0; i < rig.cameras.size(); ++i)
    cams.push_back({rig.cameras[i].name, std::move(sources[i]), camera_pipeline(rig.cameras[i])});
  return camera::CameraSet(std::move(cams));
}

camera::CameraSet open_rig_cameras(const RigConfig& rig, const SimSourceFn& sim) {
  std::vector<std::unique_ptr<camera::FrameSource>> sources;
  int next_sim = 0;
  for (const CameraConfig& c : rig.cameras) {
    try {
      if (c.source != "sim") {
        sources.push_back(camera::open_source(c.source));
        continue;
      }
      if (!sim)
        throw InputError("source \"sim\", but this command runs no simulator (the rig " + rig.name + " simulates '" +
                         rig.simulator + "')");
      sources.push_back(sim(next_sim++));
    } catch (const InputError& e) {
      throw InputError("camera " + c.name + ": " + e.what());
    }
  }
  return rig_cameras(rig, std::move(sources));
}

}  // namespace multiscope::rig
