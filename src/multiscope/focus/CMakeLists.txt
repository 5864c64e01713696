add_library(multiscope_focus
  measures.cpp
  peak.cpp
  target_region.cpp
  focus_io.cpp
  autofocus.cpp
  focus_keeper.cpp
  depth_from_focus.cpp
  gripper_height.cpp
)
add_library(multiscope::focus ALIAS multiscope_focus)
target_link_libraries(multiscope_focus PUBLIC multiscope::camera multiscope::stage multiscope::track opencv_core
  PRIVATE opencv_imgproc)
# Vectorisation hints (#pragma omp simd) only; no OpenMP runtime. clang at -O1
# (the fuzz build) may not take them and warns: the loops are right either way.
target_compile_options(multiscope_focus PRIVATE -fopenmp-simd $<$<CXX_COMPILER_ID:Clang>:-Wno-pass-failed>)
