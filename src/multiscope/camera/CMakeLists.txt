add_library(multiscope_camera frame_source.cpp memory_source.cpp camera_set.cpp pixel_format.cpp aravis_uri.cpp
  aravis_device.cpp aravis_source.cpp camera_list.cpp)
add_library(multiscope::camera ALIAS multiscope_camera)
target_link_libraries(multiscope_camera PUBLIC multiscope::filter opencv_core PRIVATE opencv_imgcodecs opencv_imgproc
  opencv_videoio)

# GenICam cameras through libaravis-0.8 (libaravis-dev). Private: no header of
# the module's interface includes arv.h. GLOBAL so that the tests, which drive
# Aravis's in-process fake camera directly, can link it too. Its pkg-config
# flags (aravis, glib, gio, libxml2, libusb include directories and -pthread)
# come out the same from one configure to the next: checked on two configures
# of a fresh build directory, as libzmq's were not.
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET GLOBAL aravis-0.8)
target_link_libraries(multiscope_camera PRIVATE PkgConfig::ARAVIS)
