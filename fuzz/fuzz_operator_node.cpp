// The operator node's request handling (nodes/operator_node.h,
// OperatorNode::answer): any bytes as one request on its command socket.
// Its stage client points at a port nobody serves: the node is never run,
// only asked. Its master is the relayed one, so that MasterInput requests
// reach its checks.
#include <memory>

#include "fuzz_input.h"
#include "multiscope/nodes/operator_node.h"
#include "multiscope/rig/rig_config.h"
#include "node_reply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static std::unique_ptr<multiscope::nodes::OperatorNode> node = [] {
    multiscope::nodes::OperatorNodeOptions o;
    o.curve = false;
    o.stage.endpoint = "tcp://127.0.0.1:9";
    o.travel = multiscope::rig::rig_preset("paper").stage;
    multiscope::nodes::RelayedMasterLimits limits;
    limits.arm = true;
    limits.max_scale_um_s = o.travel.max_speed_um_s;
    return std::make_unique<multiscope::nodes::OperatorNode>(
        o, std::make_unique<multiscope::nodes::RelayedMaster>(limits));
  }();
  multiscope::fuzz::check_reply(node->answer(multiscope::fuzz::text_of(data, size)));
  return 0;
}
