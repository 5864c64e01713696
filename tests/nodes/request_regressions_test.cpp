// The nodes' request handling in process (answer(): the parse, dedup and
// dispatch of their command sockets), fed the requests the fuzzers
// (fuzz/fuzz_*_node.cpp) found crashing: each now gets a clear error reply.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/core.hpp>

#include "multiscope/camera/memory_source.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/net/protocol.h"
#include "multiscope/nodes/vision_node.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::nodes {
namespace {

namespace pb = net::pb;

class VisionRequests : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("multiscope-vision-requests-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    VisionNodeOptions o;
    o.rig = rig::rig_preset("paper");
    o.curve = false;
    o.parts_db = (dir_ / "parts.sqlite").string();
    db::PartsDb::open(o.parts_db);
    o.stage.endpoint = "tcp://127.0.0.1:9";
    const rig::RigConfig rig = o.rig;
    o.open_cameras = [rig](stage::StagePositionFn) {
      std::vector<camera::CameraSet::Camera> cams;
      for (const auto& c : rig.cameras) {
        camera::CameraSet::Camera cam;
        cam.name = c.name;
        cam.source = std::make_unique<camera::MemorySource>(
            std::vector<cv::Mat>{cv::Mat(c.geometry.size_px, CV_8UC1, cv::Scalar(128))}, c.name, true);
        cams.push_back(std::move(cam));
      }
      return camera::CameraSet(std::move(cams));
    };
    node_ = std::make_unique<VisionNode>(o);
  }
  void TearDown() override {
    node_.reset();
    std::filesystem::remove_all(dir_);
  }
  pb::Reply stream(double max_fps, double lease_s) {
    pb::Envelope e;
    e.set_version(net::kProtocolVersion);
    e.set_command_id(std::to_string(++ids_));
    e.set_client("fuzz");
    e.mutable_stream_frames()->set_enable(true);
    e.mutable_stream_frames()->add_views(1);
    e.mutable_stream_frames()->set_max_fps(max_fps);
    e.mutable_stream_frames()->set_lease_s(lease_s);
    const pb::Reply r = node_->answer(e.SerializeAsString());
    node_->step_frame();  // the stream's period is computed when it publishes
    return r;
  }

  std::filesystem::path dir_;
  std::unique_ptr<VisionNode> node_;
  int ids_ = 0;
};

TEST_F(VisionRequests, AStreamRateOrLeaseTheClockCannotHoldIsABadArgument) {
  // Found by fuzz_vision_node: max_fps 7.6e-115 made the period 1.3e114 s,
  // outside the clock's range (undefined behaviour, UBSan).
  pb::Reply r = stream(7.6138255119469477e-115, 1);
  EXPECT_EQ(r.code(), pb::BAD_ARGUMENT);
  EXPECT_NE(r.reason().find("stream_frames.max_fps"), std::string::npos) << r.reason();
  r = stream(10, 1e300);
  EXPECT_EQ(r.code(), pb::BAD_ARGUMENT);
  EXPECT_NE(r.reason().find("stream_frames.lease_s"), std::string::npos) << r.reason();
  r = stream(1e9, 1);
  EXPECT_EQ(r.code(), pb::BAD_ARGUMENT);
  // The defaults and ordinary values still stream.
  EXPECT_TRUE(stream(0, 0).ok());
  EXPECT_TRUE(stream(30, 2).ok());
}

}  // namespace
}  // namespace multiscope::nodes
