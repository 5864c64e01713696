# End-to-end tests of the operator page in Debian's Chromium (docs/web.md):
# node's test runner with playwright-core, against the real nodes on loopback.
# Screenshots and figures land in web-artifacts/ under this build folder.
set(MULTISCOPE_WEB_TEST_ENV
  MULTISCOPE_BIN=$<TARGET_FILE:multiscope>
  MULTISCOPE_WEB_NODE_MODULES=${MULTISCOPE_WEB_NODE_MODULES}
  MULTISCOPE_WEB_ARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/web-artifacts)
if(NOT MULTISCOPE_TEST_BINARIES OR "test_web_e2e" IN_LIST MULTISCOPE_TEST_BINARIES)
foreach(suite stage views centre focus assemble gamepad)
  add_test(NAME test_web_e2e_${suite}
    COMMAND ${MULTISCOPE_NODE} --test --test-concurrency=1 ${CMAKE_CURRENT_SOURCE_DIR}/${suite}.test.mjs)
  set_tests_properties(test_web_e2e_${suite} PROPERTIES ENVIRONMENT "${MULTISCOPE_WEB_TEST_ENV}" TIMEOUT 300
    # Browser and nodes take most of the two cores.
    RUN_SERIAL TRUE LABELS threaded)
endforeach()
# The page's pacing on its own: node, no browser.
add_test(NAME test_web_pacer COMMAND ${MULTISCOPE_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/frame_pacer.test.mjs)
endif()

multiscope_test(test_web web_units_test.cpp api_requests_test.cpp LINK multiscope::web THREADED)
