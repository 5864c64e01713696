#pragma once
// A rig's cameras, built in one place: each camera of the config becomes a
// named source with its own pipeline (camera::CameraSet). Sources come from
// their URIs (file:, video:, device:) or, for "sim" cameras, from the
// simulator's sources the caller gives (sim::camera_sources): the rig knows
// no simulator.
#include <functional>
#include <memory>
#include <vector>

#include "multiscope/camera/camera_set.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::rig {

// Makes the source of the rig's k-th "sim" camera (k = 0, 1, ... in rig order).
using SimSourceFn = std::function<std::unique_ptr<camera::FrameSource>(int k)>;

// InputError naming the camera: a source that cannot be opened, a bad
// pipeline, or "sim" cameras when `sim` is empty (this caller does not simulate).
camera::CameraSet open_rig_cameras(const RigConfig& rig, const SimSourceFn& sim = {});

// The rig's names and pipelines around sources the caller opened (one per
// camera, in camera order): frames from files, memory or a replay.
camera::CameraSet rig_cameras(const RigConfig& rig, std::vector<std::unique_ptr<camera::FrameSource>> sources);

}  // namespace multiscope::rig
