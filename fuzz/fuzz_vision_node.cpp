// The vision node's request handling (nodes/vision_node.h,
// VisionNode::answer): any bytes as one request on its command socket, then
// one frame set tracked, so that targets, streams and pipelines the request
// set meet frames. Three cameras of the paper rig replay a noise frame from
// memory; the parts database is empty (a request naming a part gets
// UNKNOWN_PART or BAD_ARGUMENT); the stage node's port is served by nobody,
// so a task that starts fails on its stage after a short timeout.
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>

#include "fuzz_input.h"
#include "multiscope/camera/memory_source.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/nodes/vision_node.h"
#include "multiscope/rig/rig_config.h"
#include "node_reply.h"

namespace {
multiscope::camera::CameraSet noise_cameras(const multiscope::rig::RigConfig& rig) {
  std::vector<multiscope::camera::CameraSet::Camera> cams;
  for (const auto& c : rig.cameras) {
    cv::Mat frame(c.geometry.size_px, CV_8UC1);
    cv::randu(frame, 0, 256);
    multiscope::camera::CameraSet::Camera cam;
    cam.name = c.name;
    cam.source = std::make_unique<multiscope::camera::MemorySource>(std::vector<cv::Mat>{frame}, c.name, true);
    cams.push_back(std::move(cam));
  }
  return multiscope::camera::CameraSet(std::move(cams));
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static std::unique_ptr<multiscope::nodes::VisionNode> node = [] {
    multiscope::nodes::VisionNodeOptions o;
    o.rig = multiscope::rig::rig_preset("paper");
    o.curve = false;
    const std::string db = "fuzz-vision-" + std::to_string(getpid()) + ".sqlite";
    std::filesystem::remove(db);
    multiscope::db::PartsDb::open(db);  // an empty database
    o.parts_db = db;
    o.stage.endpoint = "tcp://127.0.0.1:9";
    o.stage.timeout = std::chrono::milliseconds(20);
    o.stage.attempts = 1;
    const multiscope::rig::RigConfig rig = o.rig;
    o.open_cameras = [rig](multiscope::stage::StagePositionFn) { return noise_cameras(rig); };
    return std::make_unique<multiscope::nodes::VisionNode>(o);
  }();
  multiscope::fuzz::check_reply(node->answer(multiscope::fuzz::text_of(data, size)));
  node->step_frame();
  return 0;
}
