add_library(multiscope_common base64.cpp z85_key.cpp)
add_library(multiscope::common ALIAS multiscope_common)
target_include_directories(multiscope_common PUBLIC ${PROJECT_SOURCE_DIR}/src)
