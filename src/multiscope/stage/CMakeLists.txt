add_library(multiscope_stage stage.cpp stage_travel_json.cpp simulated_stage.cpp)
add_library(multiscope::stage ALIAS multiscope_stage)
target_link_libraries(multiscope_stage PUBLIC multiscope::common nlohmann_json::nlohmann_json)
