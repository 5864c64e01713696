#include "multiscope/nodes/move_states.h"

namespace multiscope::nodes {

namespace pb = net::pb;

pb::MoveState move_state_of(stage::MoveStatus s) {
  switch (s) {
    case stage::MoveStatus::done:
      return pb::DONE;
    case stage::MoveStatus::refused:
      return pb::MOVE_REFUSED;
    case stage::MoveStatus::timed_out:
      return pb::TIMED_OUT;
    case stage::MoveStatus::stopped:
      return pb::STOPPED;
  }
  return pb::MOVE_STATE_UNSPECIFIED;
}

stage::MoveStatus move_status_of(pb::MoveState s) {
  switch (s) {
    case pb::DONE:
      return stage::MoveStatus::done;
    case pb::MOVE_REFUSED:
      return stage::MoveStatus::refused;
    case pb::TIMED_OUT:
      return stage::MoveStatus::timed_out;
    default:
      return stage::MoveStatus::stopped;
  }
}

}  // namespace multiscope::nodes
