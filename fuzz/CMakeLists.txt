# libFuzzer targets (docs/reliability.md): one file per target, each linked
# to the fewest modules it needs, so the fuzz tree builds only those.
# Configured by the fuzz preset (clang-14, ASan + UBSan, MULTISCOPE_FUZZ);
# `make fuzz` builds and runs them.
set(MULTISCOPE_FUZZ_TARGETS "" CACHE INTERNAL "")
# The instrumentation keeps clang from vectorising the matcher's `omp simd`
# loops as asked (-Wpass-failed): a note on this build's optimiser, not on the code.
target_compile_options(multiscope_match PRIVATE -Wno-pass-failed)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # its query-string parser, as the web node's

# multiscope_fuzz(NAME SOURCES_AND_LIBRARIES...): .cpp arguments are sources.
function(multiscope_fuzz name)
  set(sources)
  set(libs)
  foreach(a ${ARGN})
    if(a MATCHES "\\.cpp$")
      list(APPEND sources ${a})
    else()
      list(APPEND libs ${a})
    endif()
  endforeach()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${libs})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz/bin)
  set(MULTISCOPE_FUZZ_TARGETS ${MULTISCOPE_FUZZ_TARGETS} ${name} CACHE INTERNAL "")
endfunction()

# The parsers: the library modules below the nodes, or the one source file
# of a module above them (compiled in, so that this tree never builds the
# nodes, the messages or the databases for them).
multiscope_fuzz(fuzz_filter_pipeline fuzz_filter_pipeline.cpp multiscope::filter)
multiscope_fuzz(fuzz_model_file fuzz_model_file.cpp multiscope::match)
multiscope_fuzz(fuzz_stage_replies fuzz_stage_replies.cpp multiscope::stage)
multiscope_fuzz(fuzz_ome_tiff fuzz_ome_tiff.cpp multiscope::record)
multiscope_fuzz(fuzz_rig_json fuzz_rig_json.cpp ${PROJECT_SOURCE_DIR}/src/multiscope/rig/rig_config.cpp
  multiscope::camera multiscope::filter multiscope::geometry multiscope::stage nlohmann_json::nlohmann_json)
multiscope_fuzz(fuzz_master_script fuzz_master_script.cpp ${PROJECT_SOURCE_DIR}/src/multiscope/nodes/master_device.cpp
  multiscope::common opencv_core nlohmann_json::nlohmann_json)
multiscope_fuzz(fuzz_web_api fuzz_web_api.cpp ${PROJECT_SOURCE_DIR}/src/multiscope/web/api_requests.cpp
  ${PROJECT_SOURCE_DIR}/src/multiscope/web/levels_text.cpp multiscope::filter PkgConfig::CPPHTTPLIB
  nlohmann_json::nlohmann_json)
set(MULTISCOPE_FUZZ_PARSERS ${MULTISCOPE_FUZZ_TARGETS})

# The nodes' request handlers (the whole node library).
multiscope_fuzz(fuzz_stage_node fuzz_stage_node.cpp multiscope::nodes)
multiscope_fuzz(fuzz_vision_node fuzz_vision_node.cpp multiscope::nodes)
multiscope_fuzz(fuzz_operator_node fuzz_operator_node.cpp multiscope::nodes)

add_custom_target(fuzz_parsers DEPENDS ${MULTISCOPE_FUZZ_PARSERS})
add_custom_target(fuzz_targets DEPENDS ${MULTISCOPE_FUZZ_TARGETS})
