add_library(multiscope_sim
  random.cpp
  optics.cpp
  scene.cpp
  shapes.cpp
  coverage.cpp
  defocus.cpp
  compositor.cpp
  plate.cpp
  sensor.cpp
  truth.cpp
  gripping.cpp
  microscope.cpp
  sim_camera.cpp
)
add_library(multiscope::sim ALIAS multiscope_sim)
target_link_libraries(multiscope_sim PUBLIC multiscope::camera multiscope::stage multiscope::geometry multiscope::image opencv_core
  nlohmann_json::nlohmann_json PRIVATE opencv_imgproc)
# -fno-math-errno: sqrt vectorises (errno is never read here).
target_compile_options(multiscope_sim PRIVATE -fopenmp-simd -fno-math-errno $<$<CXX_COMPILER_ID:Clang>:-Wno-pass-failed>)
