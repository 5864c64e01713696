# nodes: the node processes' logic (the CLI shells in apps/multiscope/cmd_node.cpp
# only parse arguments and signals), as a library so tests can run it in-process.
add_library(multiscope_nodes
  node_security.cpp
  stage_node.cpp
  remote_stage.cpp
  frame_handoff.cpp
  center_task.cpp
  target_messages.cpp
  vision_node.cpp
  vision_targets.cpp
  vision_requests.cpp
  vision_task.cpp
  vision_focus.cpp
  master_device.cpp
  operator_node.cpp
)
add_library(multiscope::nodes ALIAS multiscope_nodes)
target_link_libraries(multiscope_nodes PUBLIC multiscope::net multiscope::rig multiscope::control multiscope::focus multiscope::db
  PRIVATE nlohmann_json::nlohmann_json opencv_imgcodecs)
