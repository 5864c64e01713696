#include "multiscope/rig/rig_cameras.h"

#include <filesystem>

#include "multiscope/common/error.h"
#include "multiscope/record/replay_source.h"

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

std::unique_ptr<camera::FrameSource> open_camera_source(const std::string& uri, const std::string& camera_name) {
  if (record::is_replay_uri(uri)) return record::open_replay(uri, camera_name);
  return camera::open_source(uri);
}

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
  if (rig.cameras.empty()) throw InputError("rig " + rig.name + ": no cameras");
  std::vector<camera::CameraSet::Camera> cams;
  int next_sim = 0;
  for (const CameraConfig& c : rig.cameras) {
    camera::CameraSet::Camera cam{c.name, nullptr, camera_pipeline(c)};
    try {
      if (c.source != "sim") {
        cam.source = open_camera_source(c.source, c.name);
        // A real camera that fails is opened again from its URI: only it goes down.
        cam.reopen = [uri = c.source, name = c.name] { return open_camera_source(uri, name); };
      } else if (!sim) {
        throw InputError("source \"sim\", but this command runs no simulator (the rig " + rig.name + " simulates '" +
                         rig.simulator + "')");
      } else {
        cam.source = sim(next_sim++);
      }
    } catch (const InputError& e) {
      throw InputError("camera " + c.name + ": " + e.what());
    }
    cams.push_back(std::move(cam));
  }
  return camera::CameraSet(std::move(cams));
}

RigConfig replay_rig(const std::string& dir, bool recorded_speed) {
  const std::string file = (std::filesystem::path(dir) / "rig.json").string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError("replay:" + dir + ": not a recording (no rig.json in it)");
  RigConfig rig = load_rig(file);
  for (CameraConfig& c : rig.cameras) {
    c.source =
        record::replay_uri({dir, c.name, recorded_speed ? record::ReplaySpeed::recorded : record::ReplaySpeed::fast});
    record::ReplaySource probe(dir, c.name);  // InputError now rather than at the first frame
  }
  return rig;
}

RigConfig load_rig_or_replay(const std::string& spec) {
  if (!record::is_replay_uri(spec)) return load_rig(spec);
  const record::ReplayUri u = record::parse_replay_uri(spec);
  if (!u.camera.empty()) throw InputError("rig " + spec + ": a replayed rig replays all its cameras (no #CAMERA)");
  return replay_rig(u.dir, u.speed == record::ReplaySpeed::recorded);
}

record::RecorderOptions recording_options(const RigConfig& rig, const std::string& dir) {
  record::RecorderOptions o;
  o.dir = dir;
  o.rig_json = rig_to_json_text(rig);
  for (const CameraConfig& c : rig.cameras) {
    // One pixel's width and height in um: the columns of the affine's inverse.
    const cv::Matx22d a(c.geometry.px_from_um(0, 0), c.geometry.px_from_um(0, 1), c.geometry.px_from_um(1, 0),
                        c.geometry.px_from_um(1, 1));
    const cv::Matx22d inv = a.inv();
    record::RecordedCamera r;
    r.name = c.name;
    r.size_px = c.geometry.size_px;
    r.um_per_px_x = std::hypot(inv(0, 0), inv(1, 0));
    r.um_per_px_y = std::hypot(inv(0, 1), inv(1, 1));
    o.cameras.push_back(r);
  }
  return o;
}

}  // namespace multiscope::rig
