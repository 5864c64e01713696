add_library(multiscope_match
  angle_range.cpp
  scale_range.cpp
  range_text.cpp
  corr_kernel.cpp
  template_variant.cpp
  rotated_score.cpp
  pose_refiner.cpp
  variant_cache.cpp
  ncc_model.cpp
  level_search.cpp
  candidates.cpp
  final_pose.cpp
  pyramid_search.cpp
  ncc_search.cpp
  overlap.cpp
  placement_scan.cpp
)
add_library(multiscope::match ALIAS multiscope_match)
target_link_libraries(multiscope_match PUBLIC multiscope::image opencv_core
  PRIVATE opencv_imgproc nlohmann_json::nlohmann_json)
# Vectorisation hints (#pragma omp simd) only; no OpenMP runtime.
target_compile_options(multiscope_match PRIVATE -fopenmp-simd)
