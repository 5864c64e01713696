add_library(multiscope_core
  sim/random.cpp
  sim/optics.cpp
  sim/scene.cpp
  sim/shapes.cpp
  sim/coverage.cpp
  sim/compositor.cpp
  sim/plate.cpp
  sim/sensor.cpp
  sim/truth.cpp
  sim/microscope.cpp
  common/base64.cpp
  image/grey.cpp
  image/pyramid.cpp
  image/synthetic.cpp
  match/angle_range.cpp
  match/corr_kernel.cpp
  match/template_variant.cpp
  match/rotated_score.cpp
  match/pose_refiner.cpp
  match/ncc_model.cpp
  match/ncc_search.cpp
  match/overlap.cpp
  match/placement_scan.cpp
  rig/view_geometry.cpp
  rig/rig_config.cpp
  rig/calibration.cpp
  camera/frame_source.cpp
  camera/rig_cameras.cpp
  stage/stage.cpp
  stage/simulated_stage.cpp
  track/multi_view_tracker.cpp
  track/teach.cpp
  control/selective_fov.cpp
)
add_library(multiscope::core ALIAS multiscope_core)
target_include_directories(multiscope_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(multiscope_core PUBLIC ${OpenCV_LIBS} PRIVATE nlohmann_json::nlohmann_json)
# Vectorisation hints (#pragma omp simd) only; no OpenMP runtime.
target_compile_options(multiscope_core PRIVATE -fopenmp-simd)

# Noise exclusion: steps, the pipeline text and the notch filter.
target_sources(multiscope_core PRIVATE
  filter/args.cpp
  filter/binarize.cpp
  filter/convolve.cpp
  filter/edges.cpp
  filter/fft.cpp
  filter/histogram.cpp
  filter/levels.cpp
  filter/morphology.cpp
  filter/notch.cpp
  filter/peaks.cpp
  filter/pipeline.cpp
  filter/rank.cpp
  filter/spectrum.cpp
  filter/steps.cpp
)
target_link_libraries(multiscope_core PRIVATE PkgConfig::FFTW3F opencv_ximgproc)

# The parts database: a library of its own (it needs SQLite; the core does not).
add_subdirectory(db)
# Messages and ZeroMQ plumbing (protobuf, libzmq), and the nodes on top of them.
add_subdirectory(net)
add_subdirectory(nodes)
# The web node: the operator page over HTTP (cpp-httplib), a client of the nodes.
add_subdirectory(web)
