# The top of the library: it may use every module below it but the simulator.
add_library(multiscope_rig rig_config.cpp calibration.cpp rig_cameras.cpp)
add_library(multiscope::rig ALIAS multiscope_rig)
target_link_libraries(multiscope_rig PUBLIC multiscope::geometry multiscope::stage multiscope::camera multiscope::filter multiscope::record
  PRIVATE multiscope::match opencv_calib3d opencv_imgproc nlohmann_json::nlohmann_json)
