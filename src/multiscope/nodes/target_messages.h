#pragma once
// The tracker's results as protobuf messages (telemetry and replies).
#include "multiscope/track/multi_view_tracker.h"
#include "multiscope/net/protocol.h"

namespace multiscope::nodes {

// A target's state in every view, under the node's id for it.
net::pb::TargetState to_message(const track::TargetState& s, int id);
net::pb::TargetDistance to_message(const track::TargetDistance& d);

}  // namespace multiscope::nodes
