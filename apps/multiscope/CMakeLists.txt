add_executable(multiscope main.cpp exit_status.cpp stop_signals.cpp cmd_match.cpp cmd_example.cpp cmd_rig.cpp cmd_simulate.cpp cmd_calibrate.cpp
  cmd_filter.cpp cmd_histogram.cpp cmd_spectrum.cpp cmd_focus.cpp gnuplot.cpp output_dir.cpp)
target_link_libraries(multiscope PRIVATE multiscope::library CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(multiscope PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# The nodes and their keys (ZeroMQ + protobuf, docs/net.md).
target_sources(multiscope PRIVATE cmd_node.cpp cmd_keys.cpp sim_stage_world.cpp)
target_sources(multiscope PRIVATE cmd_task.cpp)
target_sources(multiscope PRIVATE cmd_serve.cpp)
target_link_libraries(multiscope PRIVATE multiscope::nodes)
# The parts database (docs/db.md).
target_sources(multiscope PRIVATE cmd_parts.cpp)
# One target through any footage (docs/track.md), and recordings (docs/record.md).
target_sources(multiscope PRIVATE cmd_track.cpp cmd_record.cpp)
target_link_libraries(multiscope PRIVATE multiscope::db)
# The paper's experiments and the demo (experiments/).
target_sources(multiscope PRIVATE cmd_experiment.cpp cmd_demo.cpp)
target_link_libraries(multiscope PRIVATE multiscope::experiments)
# The web node (docs/web.md).
target_sources(multiscope PRIVATE cmd_web.cpp)
target_link_libraries(multiscope PRIVATE multiscope::web)
# One stage driven directly, and what is attached (docs/devices.md).
target_sources(multiscope PRIVATE cmd_stage.cpp cmd_devices.cpp)
# Cameras: list, info, grab (docs/camera.md).
target_sources(multiscope PRIVATE cmd_camera.cpp)
# CLI11 2.1 is header-only and costs about ten seconds of compiling in every
# file that includes it, more than most subcommands' own code: batches of
# files pay it a few times instead of once per subcommand. A file's
# file-local names must therefore differ from those of the other subcommands.
set_target_properties(multiscope PROPERTIES UNITY_BUILD ${MULTISCOPE_UNITY_APP} UNITY_BUILD_BATCH_SIZE 7)
