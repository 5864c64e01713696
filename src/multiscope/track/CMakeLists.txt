add_library(multiscope_track multi_view_tracker.cpp teach.cpp sequence_tracker.cpp gripper_path.cpp)
add_library(multiscope::track ALIAS multiscope_track)
target_link_libraries(multiscope_track PUBLIC multiscope::match multiscope::geometry PRIVATE opencv_imgproc)
