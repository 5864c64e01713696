add_library(multiscope_image grey.cpp pyramid.cpp synthetic.cpp)
add_library(multiscope::image ALIAS multiscope_image)
target_link_libraries(multiscope_image PUBLIC multiscope::common opencv_core PRIVATE opencv_imgproc opencv_imgcodecs)
