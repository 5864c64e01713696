include(GoogleTest)

# Real images from Debian packages are unpacked here by scripts/fetch-test-data.sh
# (`make testdata`); tests that need them skip with a message when absent.
set(MULTISCOPE_TESTDATA_DIR "${PROJECT_BINARY_DIR}/testdata" CACHE PATH "Unpacked test images")

# multiscope_test(NAME SOURCES... [LINK targets...] [THREADED] [PROPERTIES ctest properties...]):
# one test binary, linked to the modules it tests (the simulator is every
# test's ground truth, so tests may use any module; the library itself may
# not, scripts/check_layers.py).
# THREADED: its tests get the ctest label "threaded", which make test-tsan runs.
# PROPERTIES: more ctest properties for each of its tests (a RESOURCE_LOCK).
#
# MULTISCOPE_TEST_BINARIES (a ;-list, empty: all) defines only those test
# binaries: the sanitizers' CI forms build and run a part of the suite.
set(MULTISCOPE_TEST_BINARIES "" CACHE STRING "Only these test binaries (empty: all)")
function(multiscope_test name)
  if(MULTISCOPE_TEST_BINARIES AND NOT name IN_LIST MULTISCOPE_TEST_BINARIES)
    return()
  endif()
  cmake_parse_arguments(PARSE_ARGV 1 T "THREADED" "" "LINK;PROPERTIES")
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${T_LINK} GTest::gtest_main nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    MULTISCOPE_BIN="$<TARGET_FILE:multiscope>"
    MULTISCOPE_TESTDATA_DEFAULT="${MULTISCOPE_TESTDATA_DIR}")
  add_dependencies(${name} multiscope)
  set(props ${T_PROPERTIES})
  if(T_THREADED)
    list(APPEND props LABELS threaded)
  endif()
  if(props)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES ${props})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120)
  endif()
endfunction()

multiscope_test(test_geometry geometry/view_geometry_test.cpp LINK multiscope::geometry)
multiscope_test(test_image image/grey_test.cpp image/pyramid_test.cpp LINK multiscope::image opencv_imgproc opencv_imgcodecs)
multiscope_test(test_match
  match/corr_kernel_test.cpp
  match/angle_range_test.cpp
  match/ncc_search_test.cpp
  match/ncc_search_cases_test.cpp
  match/ncc_model_test.cpp
  match/real_images_test.cpp
  match/rotated_score_test.cpp
  match/scale_search_test.cpp
  match/pose_refiner_test.cpp
  LINK multiscope::match opencv_imgproc opencv_imgcodecs
)
multiscope_test(test_cli match/cli_test.cpp LINK multiscope::image opencv_imgcodecs)
multiscope_test(test_sim
  sim/coverage_test.cpp
  sim/optics_test.cpp
  sim/scene_test.cpp
  sim/render_test.cpp
  sim/realistic_test.cpp
  sim/truth_test.cpp
  sim/sim_camera_test.cpp
  sim/depth_test.cpp
  sim/gripping_test.cpp
  LINK multiscope::sim opencv_imgproc
)
multiscope_test(test_rig rig/rig_config_test.cpp rig/calibration_test.cpp rig/calibration_sim_test.cpp
  rig/rig_cameras_test.cpp rig/cli_rig_test.cpp LINK multiscope::rig multiscope::sim)
multiscope_test(test_camera camera/frame_source_test.cpp camera/pixel_format_test.cpp camera/aravis_uri_test.cpp
  camera/aravis_fake_test.cpp camera/camera_set_reconnect_test.cpp LINK multiscope::camera PkgConfig::ARAVIS
  opencv_imgcodecs opencv_imgproc opencv_videoio THREADED)
# Real GigE Vision on loopback: each test runs arv-fake-gv-camera-0.8 on
# 127.0.0.1:3956, which only one process can hold at a time.
multiscope_test(test_camera_gige camera/aravis_gige_test.cpp LINK multiscope::camera PkgConfig::ARAVIS THREADED
  PROPERTIES RESOURCE_LOCK gige_loopback_camera)
multiscope_test(test_camera_cli camera/cli_camera_test.cpp LINK multiscope::image opencv_imgcodecs
  PROPERTIES RESOURCE_LOCK gige_loopback_camera)
# The stage drivers' emulators: PI GCS 2.0 and Zaber ASCII controllers as a
# real process on a pty and TCP, with injectable faults (our own code, from
# the public protocol descriptions; linked into nothing of the library).
add_executable(stage-emulator stage/emulator/stage_emulator.cpp stage/emulator/emulated_axis.cpp
  stage/emulator/pi_gcs_emulator.cpp stage/emulator/zaber_emulator.cpp)
target_link_libraries(stage-emulator PRIVATE nlohmann_json::nlohmann_json util)
set_target_properties(stage-emulator PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
multiscope_test(test_stage stage/simulated_stage_test.cpp stage/simulated_manipulator_test.cpp stage/stage_uri_test.cpp stage/pi_gcs_reply_test.cpp
  stage/zaber_reply_test.cpp stage/pi_gcs_stage_test.cpp stage/zaber_stage_test.cpp stage/device_stage_test.cpp
  stage/cli_stage_test.cpp LINK multiscope::stage THREADED)
if(TARGET test_stage)
  target_compile_definitions(test_stage PRIVATE MULTISCOPE_STAGE_EMULATOR="$<TARGET_FILE:stage-emulator>")
  add_dependencies(test_stage stage-emulator)
endif()
multiscope_test(test_track track/multi_view_tracker_test.cpp track/sequence_tracker_test.cpp track/gripper_path_test.cpp LINK multiscope::track multiscope::rig multiscope::sim THREADED)
# Recordings: OME-TIFF through libtiff, events, replay; read back by tifffile
# (Debian's python3-tifffile) too, with a python3 that has it.
set(MULTISCOPE_TIFFFILE_PYTHON "" CACHE FILEPATH "A python3 that imports tifffile (found when empty)")
if(NOT MULTISCOPE_TIFFFILE_PYTHON)
  find_package(Python3 COMPONENTS Interpreter)
  foreach(py ${Python3_EXECUTABLE} /usr/bin/python3)
    execute_process(COMMAND ${py} -c "import tifffile" RESULT_VARIABLE tifffile_missing OUTPUT_QUIET ERROR_QUIET)
    if(tifffile_missing EQUAL 0)
      set(MULTISCOPE_TIFFFILE_PYTHON ${py} CACHE FILEPATH "A python3 that imports tifffile (found when empty)" FORCE)
      break()
    endif()
  endforeach()
endif()
multiscope_test(test_record record/ome_tiff_test.cpp record/recorder_test.cpp LINK multiscope::record THREADED)
if(TARGET test_record)
  target_compile_definitions(test_record PRIVATE MULTISCOPE_TIFFFILE_PYTHON="${MULTISCOPE_TIFFFILE_PYTHON}"
    MULTISCOPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# multiscope track and record through the binary.
multiscope_test(test_track_cli track/cli_track_test.cpp LINK multiscope::db opencv_imgcodecs)
multiscope_test(test_record_cli record/cli_record_test.cpp record/node_record_test.cpp LINK multiscope::nodes)
# A simulated run recorded while tracked, replayed through the same tracker.
multiscope_test(test_replay record/replay_tracking_test.cpp LINK multiscope::experiments)
multiscope_test(test_control control/selective_fov_test.cpp control/assembly_plan_test.cpp LINK multiscope::control multiscope::sim)
# Focus: measures, peak fits, autofocus on the simulated stage, keeping focus, depth from focus.
multiscope_test(test_focus
  focus/measures_test.cpp
  focus/peak_test.cpp
  focus/autofocus_test.cpp
  focus/keeper_test.cpp
  focus/depth_from_focus_test.cpp
  focus/gripper_height_test.cpp
  LINK multiscope::focus multiscope::rig multiscope::sim opencv_imgproc
)
# The measures again on the portable loops, as an x86-64 without AVX2 runs them.
if(TARGET test_focus)
  add_test(NAME test_focus_portable_simd COMMAND test_focus --gtest_filter=FocusMeasures.*)
  set_tests_properties(test_focus_portable_simd PROPERTIES ENVIRONMENT "MULTISCOPE_SIMD=sse2")
endif()
multiscope_test(test_focus_cli focus/cli_focus_test.cpp focus/cli_experiment_focus_test.cpp
  LINK multiscope::image opencv_imgproc opencv_imgcodecs)
multiscope_test(test_filter
  filter/fft_test.cpp
  filter/histogram_levels_test.cpp
  filter/notch_test.cpp
  filter/notch_reuse_test.cpp
  filter/morphology_test.cpp
  filter/local_steps_test.cpp
  filter/pipeline_test.cpp
  filter/real_images_test.cpp
  filter/matching_test.cpp
  LINK multiscope::filter multiscope::match opencv_imgproc opencv_imgcodecs
)
multiscope_test(test_filter_cli filter/cli_filter_test.cpp LINK multiscope::image opencv_imgcodecs)

# The whole matcher suite again on the portable kernels (SSE2 and plain C++),
# as an x86-64 without AVX2 would run it.
if(TARGET test_match)
  add_test(NAME test_match_portable_simd COMMAND test_match)
  set_tests_properties(test_match_portable_simd PROPERTIES ENVIRONMENT "MULTISCOPE_SIMD=sse2")
endif()

# Messaging: the protocol's envelopes, replies and keys.
multiscope_test(test_net net/protocol_test.cpp LINK multiscope::net THREADED)
# The stage, vision and operator nodes, serve and task center (real processes on loopback).
multiscope_test(test_nodes nodes/stage_node_test.cpp nodes/stage_node_arm_test.cpp nodes/gripper_world_test.cpp nodes/remote_stage_test.cpp nodes/vision_node_test.cpp
  nodes/operator_node_test.cpp nodes/relayed_master_test.cpp nodes/serve_test.cpp nodes/vision_focus_test.cpp LINK multiscope::nodes multiscope::sim THREADED)
# The assembly through the nodes (the simulated gripper; real processes on loopback). Alone: the station runs
# in real time, and with the other tests taking the two cores the jaws' tracking loses frames it needs
# (docs/control.md).
multiscope_test(test_nodes_assembly nodes/assemble_task_test.cpp LINK multiscope::nodes THREADED
  PROPERTIES RUN_SERIAL TRUE)
# The nodes' request handling in process, with the inputs the fuzzers found crashing.
multiscope_test(test_nodes_requests nodes/request_regressions_test.cpp LINK multiscope::nodes THREADED)
# The stage node on a real driver, against each stage emulator.
multiscope_test(test_nodes_devices nodes/stage_node_device_test.cpp LINK multiscope::nodes multiscope::sim THREADED)
if(TARGET test_nodes_devices)
  target_compile_definitions(test_nodes_devices PRIVATE MULTISCOPE_STAGE_EMULATOR="$<TARGET_FILE:stage-emulator>")
  add_dependencies(test_nodes_devices stage-emulator)
endif()
# The vision node on real cameras: file views and a GigE camera (the fake on
# 127.0.0.1:3956, one process at a time) unplugged and plugged in again.
multiscope_test(test_nodes_cameras nodes/vision_node_cameras_test.cpp LINK multiscope::nodes opencv_imgcodecs THREADED
  PROPERTIES RESOURCE_LOCK gige_loopback_camera)

# Faults injected into the running station: the vision and web nodes killed
# mid-task, a lossy link (an in-test TCP proxy), web clients that never read.
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# Run alone: they count a client's frames per second, which another test
# sharing the two cores would halve.
multiscope_test(test_nodes_faults nodes/fault_test.cpp LINK multiscope::nodes PkgConfig::CPPHTTPLIB THREADED
  PROPERTIES RUN_SERIAL TRUE)

# The paper's experiments (experiments/), at full size, and their CLI.
multiscope_test(test_experiments experiments/experiments_test.cpp experiments/demo_part_test.cpp
  experiments/gripper_path_sim_test.cpp experiments/assembly_test.cpp LINK multiscope::experiments)
multiscope_test(test_experiment_cli experiments/cli_experiment_test.cpp)

# The parts database (SQLite) and its CLI.
multiscope_test(test_db db/schema_test.cpp db/parts_db_test.cpp db/teach_test.cpp
  db/concurrency_test.cpp db/cli_parts_test.cpp LINK multiscope::db multiscope::rig multiscope::sim multiscope::control)

# The operator page in a real browser (Playwright + Debian chromium) against the real nodes.
add_subdirectory(web)

# The error classes through the binary and main()'s mapping (docs/errors.md).
multiscope_test(test_cli_errors cli/errors_test.cpp ${PROJECT_SOURCE_DIR}/apps/multiscope/exit_status.cpp
  LINK CLI11::CLI11 opencv_core)
if(TARGET test_cli_errors)
  target_include_directories(test_cli_errors PRIVATE ${PROJECT_SOURCE_DIR}/apps/multiscope ${PROJECT_SOURCE_DIR}/src)
endif()

# The module graph of docs/architecture.md holds every include of the library,
# and a planted upward include is caught.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/check_layers.py)
add_test(NAME layering_self_test COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/check_layers.py --self-test)
