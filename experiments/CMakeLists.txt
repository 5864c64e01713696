# The paper's experiments, re-run on the simulator (multiscope experiment, demo).
add_library(multiscope_experiments
  world.cpp
  table2.cpp
  table3.cpp
  recognition.cpp
  servo_runs.cpp
  focus_runs.cpp
  focus_figures.cpp
  results_json.cpp
  demo.cpp
  demo_part.cpp
  workcell.cpp
  assembly_runs.cpp
)
add_library(multiscope::experiments ALIAS multiscope_experiments)
target_include_directories(multiscope_experiments PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(multiscope_experiments PUBLIC multiscope::library multiscope::db nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc opencv_imgcodecs)
