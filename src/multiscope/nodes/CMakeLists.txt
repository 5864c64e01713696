# nodes: the node processes' logic (the CLI shells in apps/multiscope/cmd_node.cpp
# only parse arguments and signals), as a library so tests can run it in-process.
add_library(multiscope_nodes
  node_security.cpp
  active_motions.cpp
  move_states.cpp
  stage_node.cpp
  stage_node_arm.cpp
  remote_motions.cpp
  remote_stage.cpp
  remote_manipulator.cpp
  frame_handoff.cpp
  node_task.cpp
  center_task.cpp
  assemble_task.cpp
  target_messages.cpp
  vision_node.cpp
  vision_targets.cpp
  vision_requests.cpp
  vision_task.cpp
  vision_assembly.cpp
  vision_focus.cpp
  master_device.cpp
  relayed_master.cpp
  operator_node.cpp
)
add_library(multiscope::nodes ALIAS multiscope_nodes)
target_link_libraries(multiscope_nodes PUBLIC multiscope::net multiscope::rig multiscope::control multiscope::focus multiscope::db
  PRIVATE nlohmann_json::nlohmann_json opencv_imgcodecs)
