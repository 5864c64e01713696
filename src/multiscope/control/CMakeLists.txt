add_library(multiscope_control selective_fov.cpp assembly_plan.cpp assembly_task.cpp assembly_run_jaws.cpp)
add_library(multiscope::control ALIAS multiscope_control)
target_link_libraries(multiscope_control PUBLIC multiscope::track multiscope::stage)
