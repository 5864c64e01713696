include(GoogleTest)

# Real images from Debian packages are unpacked here by scripts/fetch-test-data.sh
# (`make testdata`); tests that need them skip with a message when absent.
set(MULTISCOPE_TESTDATA_DIR "${PROJECT_BINARY_DIR}/testdata" CACHE PATH "Unpacked test images")

# multiscope_test(NAME SOURCES... [LINK targets...]): one test binary, linked to
# the modules it tests (the simulator is every test's ground truth, so tests
# may use any module; the library itself may not, scripts/check_layers.py).
function(multiscope_test name)
  cmake_parse_arguments(PARSE_ARGV 1 T "" "" "LINK")
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${T_LINK} GTest::gtest_main nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    MULTISCOPE_BIN="$<TARGET_FILE:multiscope>"
    MULTISCOPE_TESTDATA_DEFAULT="${MULTISCOPE_TESTDATA_DIR}")
  add_dependencies(${name} multiscope)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

multiscope_test(test_geometry geometry/view_geometry_test.cpp LINK multiscope::geometry)
multiscope_test(test_image image/grey_test.cpp image/pyramid_test.cpp LINK multiscope::image opencv_imgproc opencv_imgcodecs)
multiscope_test(test_match
  match/corr_kernel_test.cpp
  match/angle_range_test.cpp
  match/ncc_search_test.cpp
  match/ncc_model_test.cpp
  match/real_images_test.cpp
  match/rotated_score_test.cpp
  match/scale_search_test.cpp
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
  LINK multiscope::sim
)
multiscope_test(test_rig rig/rig_config_test.cpp rig/calibration_test.cpp rig/calibration_sim_test.cpp
  rig/rig_cameras_test.cpp rig/cli_rig_test.cpp LINK multiscope::rig multiscope::sim)
multiscope_test(test_camera camera/frame_source_test.cpp LINK multiscope::camera opencv_imgcodecs opencv_videoio)
multiscope_test(test_stage stage/simulated_stage_test.cpp LINK multiscope::stage)
multiscope_test(test_track track/multi_view_tracker_test.cpp LINK multiscope::track multiscope::rig multiscope::sim)
multiscope_test(test_control control/selective_fov_test.cpp LINK multiscope::control multiscope::sim)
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
add_test(NAME test_match_portable_simd COMMAND test_match)
set_tests_properties(test_match_portable_simd PROPERTIES ENVIRONMENT "MULTISCOPE_SIMD=sse2")

# Messaging: the protocol's envelopes, replies and keys.
multiscope_test(test_net net/protocol_test.cpp LINK multiscope::net)
# The stage, vision and operator nodes, serve and task center (real processes on loopback).
multiscope_test(test_nodes nodes/stage_node_test.cpp nodes/remote_stage_test.cpp nodes/vision_node_test.cpp
  nodes/operator_node_test.cpp nodes/serve_test.cpp LINK multiscope::nodes multiscope::sim)

# The paper's experiments (experiments/), at full size, and their CLI.
multiscope_test(test_experiments experiments/experiments_test.cpp experiments/demo_part_test.cpp LINK multiscope::experiments)
multiscope_test(test_experiment_cli experiments/cli_experiment_test.cpp)

# The parts database (SQLite) and its CLI.
multiscope_test(test_db db/schema_test.cpp db/parts_db_test.cpp db/teach_test.cpp
  db/concurrency_test.cpp db/cli_parts_test.cpp LINK multiscope::db multiscope::rig multiscope::sim multiscope::control)

# The operator page in a real browser (Playwright + Debian chromium) against the real nodes.
add_subdirectory(web)

# The module graph of docs/architecture.md holds every include of the library,
# and a planted upward include is caught.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/check_layers.py)
add_test(NAME layering_self_test COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/check_layers.py --self-test)
