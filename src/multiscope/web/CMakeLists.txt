# web: the web node (HTTP server of the operator page, docs/web.md), a client
# of the other nodes through net/ and nodes/. Debian's cpp-httplib is a
# compiled library (libcpp-httplib-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

add_library(multiscope_web
  access.cpp
  api_requests.cpp
  levels_text.cpp
  vision_link.cpp
  page_config.cpp
  stage_link.cpp
  operator_link.cpp
  web_node.cpp
)
add_library(multiscope::web ALIAS multiscope_web)
target_link_libraries(multiscope_web PUBLIC multiscope::nodes multiscope::db
  nlohmann_json::nlohmann_json PRIVATE PkgConfig::CPPHTTPLIB)
