// The stage node's request handling (nodes/stage_node.h, StageNode::answer):
// any bytes as one request on its command socket, then one turn of its loop
// so that moves run, end and meet the watchdog. The node lives for the whole
// run, as a real one serves one request after another.
#include <chrono>
#include <memory>

#include "fuzz_input.h"
#include "multiscope/nodes/stage_node.h"
#include "multiscope/rig/rig_config.h"
#include "node_reply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static std::unique_ptr<multiscope::nodes::StageNode> node = [] {
    multiscope::nodes::StageNodeOptions o;
    o.curve = false;  // the bytes are what CURVE would hand over after the handshake
    o.travel = multiscope::rig::rig_preset("paper").stage;
    o.default_move_timeout_s = 1;
    return std::make_unique<multiscope::nodes::StageNode>(o);
  }();
  multiscope::fuzz::check_reply(node->answer(multiscope::fuzz::text_of(data, size)));
  node->turn(std::chrono::milliseconds(0));
  return 0;
}
