#pragma once
// A recording as a camera: "replay:DIR#CAMERA" reads DIR/CAMERA.ome.tif page
// after page, each frame with its recorded time (Frame::timestamp_s = the
// plane's DeltaT), stage position (Frame::stage_um) and exposure, as fast as
// it is read or, with "@recorded", no faster than it was recorded.
//
//   replay:DIR                 the recording's only camera (or the rig camera's own name)
//   replay:DIR#high            camera "high"
//   replay:DIR#high@recorded   ... at the recorded pace
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "multiscope/camera/frame_source.h"
#include "multiscope/record/ome_tiff_reader.h"

namespace multiscope::record {

enum class ReplaySpeed { fast, recorded };

struct ReplayUri {
  std::string dir, camera;  // camera "" = not named
  ReplaySpeed speed = ReplaySpeed::fast;
};

bool is_replay_uri(const std::string& uri);
// InputError naming the URI when it is not replay:DIR[#CAMERA][@fast|@recorded].
ReplayUri parse_replay_uri(const std::string& uri);
std::string replay_uri(const ReplayUri& u);

// The cameras of a recording: its NAME.ome.tif files, sorted. InputError
// when DIR is not a directory.
std::vector<std::string> recorded_cameras(const std::string& dir);

class ReplaySource : public camera::FrameSource {
 public:
  // InputError: no such recording or camera (naming the cameras there).
  ReplaySource(const std::string& dir, const std::string& camera, ReplaySpeed speed = ReplaySpeed::fast);
  std::optional<camera::Frame> read() override;
  std::string describe() const override;
  camera::SourceInfo info() const override;
  camera::SourceStats stats() const override { return {next_, 0, 0}; }
  const OmeImage& metadata() const { return reader_->metadata(); }

 private:
  std::string dir_, camera_;
  ReplaySpeed speed_;
  std::unique_ptr<OmeTiffReader> reader_;
  uint64_t next_ = 0;
  double first_t_s_ = 0;
  std::chrono::steady_clock::time_point started_;
};

// The source for a replay URI. Without a camera in it: `default_camera`
// (a rig's camera replays its own name), else the recording's only camera.
std::unique_ptr<camera::FrameSource> open_replay(const std::string& uri, const std::string& default_camera = "");

}  // namespace multiscope::record
