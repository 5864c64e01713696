add_library(multiscope_camera frame_source.cpp memory_source.cpp camera_set.cpp)
add_library(multiscope::camera ALIAS multiscope_camera)
target_link_libraries(multiscope_camera PUBLIC multiscope::filter opencv_core PRIVATE opencv_imgcodecs opencv_videoio)
