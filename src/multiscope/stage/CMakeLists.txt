# The stage: its interface, the simulated stage, and the device drivers
# (PI GCS 2.0, Zaber ASCII) over serial lines (libserialport) and TCP.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSERIALPORT REQUIRED IMPORTED_TARGET libserialport)
find_package(Threads REQUIRED)
add_library(multiscope_stage
  stage.cpp
  stage_travel_json.cpp
  simulated_stage.cpp
  manipulator.cpp
  simulated_manipulator.cpp
  stage_uri.cpp
  serial_ports.cpp
  port.cpp
  pi_gcs_reply.cpp
  pi_gcs_controller.cpp
  zaber_reply.cpp
  zaber_controller.cpp
  device_stage.cpp
  open_stage.cpp
)
add_library(multiscope::stage ALIAS multiscope_stage)
target_link_libraries(multiscope_stage PUBLIC multiscope::common nlohmann_json::nlohmann_json Threads::Threads PRIVATE PkgConfig::LIBSERIALPORT)
