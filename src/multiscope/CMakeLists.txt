add_library(multiscope_core
  common/base64.cpp
  image/grey.cpp
  image/pyramid.cpp
  image/synthetic.cpp
  match/angle_range.cpp
  match/corr_kernel.cpp
  match/template_variant.cpp
  match/pose_refiner.cpp
  match/ncc_model.cpp
  match/ncc_search.cpp
  match/overlap.cpp
  match/placement_scan.cpp
  rig/view_geometry.cpp
  rig/rig_config.cpp
  rig/calibration.cpp
  camera/frame_source.cpp
  stage/stage.cpp
  stage/simulated_stage.cpp
)
add_library(multiscope::core ALIAS multiscope_core)
target_include_directories(multiscope_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(multiscope_core PUBLIC ${OpenCV_LIBS} PRIVATE nlohmann_json::nlohmann_json)
# Vectorisation hints (#pragma omp simd) only; no OpenMP runtime.
target_compile_options(multiscope_core PRIVATE -fopenmp-simd)
