#pragma once
// A rig's cameras, built in one place: each camera of the config becomes a
// named source with its own pipeline (camera::CameraSet). Sources come from
// their URIs (file:, video:, device:, replay:) or, for "sim" cameras, from
// the simulator's sources the caller gives (sim::camera_sources): the rig
// knows no simulator. And the rig's cameras as a recording sees them.
#include <functional>
#include <memory>
#include <vector>

#include "multiscope/camera/camera_set.h"
#include "multiscope/record/recorder.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::rig {

// One camera's source from its URI: file:, video:, device: (camera::open_source)
// or replay:DIR[#CAMERA][@recorded] (record::open_replay; without a camera
// named, `camera_name`'s own). InputError as those.
std::unique_ptr<camera::FrameSource> open_camera_source(const std::string& uri, const std::string& camera_name = "");

// Makes the source of the rig's k-th "sim" camera (k = 0, 1, ... in rig order).
using SimSourceFn = std::function<std::unique_ptr<camera::FrameSource>(int k)>;

// InputError naming the camera: a source that cannot be opened, a bad
// pipeline, or "sim" cameras when `sim` is empty (this caller does not simulate).
// Every camera but the simulator's can be reopened from its URI: a
// RuntimeFailure of its source takes only that camera down, and it is opened
// again, with backoff, until it is back (camera::CameraSet). A camera that
// cannot be opened at the start is still an error.
camera::CameraSet open_rig_cameras(const RigConfig& rig, const SimSourceFn& sim = {});

// The rig's names and pipelines around sources the caller opened (one per
// camera, in camera order): frames from files, memory or a replay.
camera::CameraSet rig_cameras(const RigConfig& rig, std::vector<std::unique_ptr<camera::FrameSource>> sources);

// The rig a recording was made on (its rig.json), each camera replaying its
// own frames: source replay:DIR#NAME (@recorded at the recorded pace).
// InputError when DIR holds no rig.json or a camera has no frames there.
RigConfig replay_rig(const std::string& dir, bool recorded_speed = false);
// A preset or rig file (load_rig), or "replay:DIR[@recorded]" (replay_rig).
RigConfig load_rig_or_replay(const std::string& spec);

// What a Recorder needs to record the rig's cameras into `dir`: their names,
// frame sizes and pixel sizes (from each camera's geometry, calibrated when
// the rig says so), and the rig itself as rig.json.
record::RecorderOptions recording_options(const RigConfig& rig, const std::string& dir);

}  // namespace multiscope::rig
