add_library(multiscope_geometry view_geometry.cpp view_geometry_json.cpp convex_overlap.cpp)
add_library(multiscope::geometry ALIAS multiscope_geometry)
target_link_libraries(multiscope_geometry PUBLIC multiscope::common opencv_core nlohmann_json::nlohmann_json)
