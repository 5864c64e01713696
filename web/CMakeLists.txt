# The operator page (docs/web.md): npm packages from the committed
# package-lock.json into the build folder (npm ci), then one esbuild bundle
# into ${MULTISCOPE_WEB_DIST}, which the web node serves. Built with `all`,
# so `make build` and `make test` make it.
find_program(MULTISCOPE_NPM npm REQUIRED)
find_program(MULTISCOPE_NODE NAMES node nodejs REQUIRED)

set(MULTISCOPE_WEB_NPM_DIR ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(MULTISCOPE_WEB_NODE_MODULES ${MULTISCOPE_WEB_NPM_DIR}/node_modules CACHE INTERNAL "")
set(MULTISCOPE_WEB_DIST ${CMAKE_CURRENT_BINARY_DIR}/dist CACHE INTERNAL "")

add_custom_command(
  OUTPUT ${MULTISCOPE_WEB_NPM_DIR}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MULTISCOPE_WEB_NPM_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${MULTISCOPE_WEB_NPM_DIR}
  COMMAND ${MULTISCOPE_NPM} ci --no-audit --no-fund --loglevel=error --prefix ${MULTISCOPE_WEB_NPM_DIR}
  COMMAND ${CMAKE_COMMAND} -E touch ${MULTISCOPE_WEB_NPM_DIR}/npm-ci.stamp
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "npm ci (web page and browser tests)"
  VERBATIM)

file(GLOB MULTISCOPE_WEB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
add_custom_command(
  OUTPUT ${MULTISCOPE_WEB_DIST}/app.js ${MULTISCOPE_WEB_DIST}/index.html
  COMMAND ${MULTISCOPE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs --outdir ${MULTISCOPE_WEB_DIST}
          --node-modules ${MULTISCOPE_WEB_NODE_MODULES}
  DEPENDS ${MULTISCOPE_WEB_NPM_DIR}/npm-ci.stamp ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${MULTISCOPE_WEB_SOURCES}
  COMMENT "esbuild: the operator page"
  VERBATIM)
add_custom_target(multiscope_web_page ALL DEPENDS ${MULTISCOPE_WEB_DIST}/app.js ${MULTISCOPE_WEB_DIST}/index.html)
