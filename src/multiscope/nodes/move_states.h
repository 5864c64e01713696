#pragma once
// A move's end as the stage library says it (stage::MoveStatus) and as the
// protocol does (MoveState), both ways: the node answers in one, its clients'
// futures speak the other.
#include "multiscope/net/protocol.h"
#include "multiscope/stage/stage.h"

namespace multiscope::nodes {

net::pb::MoveState move_state_of(stage::MoveStatus s);
// MOVING and UNSPECIFIED have no end of their own: stopped.
stage::MoveStatus move_status_of(net::pb::MoveState s);

}  // namespace multiscope::nodes
