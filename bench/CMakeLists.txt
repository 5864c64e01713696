add_executable(multiscope_bench bench_match.cpp bench_sim.cpp bench_filter.cpp bench_focus.cpp)
target_link_libraries(multiscope_bench PRIVATE multiscope::library benchmark::benchmark ${OpenCV_LIBS})
# bench_filter.cpp times FFTW against cv::dft directly.
target_link_libraries(multiscope_bench PRIVATE PkgConfig::FFTW3F)
# bench_net.cpp: the stage node and telemetry on loopback (ZeroMQ).
target_sources(multiscope_bench PRIVATE bench_net.cpp)
target_link_libraries(multiscope_bench PRIVATE multiscope::nodes)
# bench_nodes.cpp: the vision node's telemetry (latency, 30 fps for a minute, memory).
target_sources(multiscope_bench PRIVATE bench_nodes.cpp)
# bench_track.cpp: filters + tracking per frame triple (experiments/ builds the scene).
target_sources(multiscope_bench PRIVATE bench_track.cpp)
target_link_libraries(multiscope_bench PRIVATE multiscope::experiments)
# bench_sequence_track.cpp: one target through footage made from real photographs
# (tests/track/photo_sequence.h, the photographs from scripts/fetch-test-data.sh).
target_sources(multiscope_bench PRIVATE bench_sequence_track.cpp)
# bench_match_photos.cpp: the matcher on real photographs (the test images of
# `make testdata`); bench_match_rig.cpp: the IC in the realistic rig's low zoom.
target_sources(multiscope_bench PRIVATE bench_match_photos.cpp bench_match_rig.cpp)
if(NOT DEFINED MULTISCOPE_TESTDATA_DIR)
  set(MULTISCOPE_TESTDATA_DIR "${PROJECT_BINARY_DIR}/testdata")
endif()
target_include_directories(multiscope_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(multiscope_bench PRIVATE MULTISCOPE_TESTDATA_DEFAULT="${MULTISCOPE_TESTDATA_DIR}")
