# The server module: the local HTTP API and static page of `clothmix view` (docs/viewer.md).
# Built only with CLOTHMIX_BUILD_VIEWER (it needs cpp-httplib, and npm to build the page).
if(NOT CLOTHMIX_BUILD_VIEWER)
  return()
endif()

# The page: viewer/ sources, npm packages from the lockfile, built by vite into the build tree
# (nothing built is committed). `clothmix view` finds it there, in the install prefix, or at
# --viewer-dir.
include(GNUInstallDirs)
find_program(CLOTHMIX_NPM npm)
if(NOT CLOTHMIX_NPM)
  message(FATAL_ERROR
    "the viewer page is built with npm (Node.js ≥ 20.19). On Debian 12 install it with:\n"
    "  sudo apt-get install -y nodejs npm\n"
    "or configure with -DCLOTHMIX_BUILD_VIEWER=OFF.")
endif()
set(CLOTHMIX_VIEWER_SOURCE_DIR ${PROJECT_SOURCE_DIR}/viewer)
set(CLOTHMIX_VIEWER_PAGE_DIR ${PROJECT_BINARY_DIR}/viewer/dist CACHE INTERNAL "built viewer page")
file(GLOB_RECURSE clothmix_viewer_sources CONFIGURE_DEPENDS
     ${CLOTHMIX_VIEWER_SOURCE_DIR}/src/*)
add_custom_command(
  OUTPUT ${PROJECT_BINARY_DIR}/viewer/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -DNPM=${CLOTHMIX_NPM} -DDIR=${CLOTHMIX_VIEWER_SOURCE_DIR}
          -DSTAMP=${PROJECT_BINARY_DIR}/viewer/npm-ci.stamp -P ${CMAKE_CURRENT_SOURCE_DIR}/npm_ci.cmake
  DEPENDS ${CLOTHMIX_VIEWER_SOURCE_DIR}/package-lock.json ${CLOTHMIX_VIEWER_SOURCE_DIR}/package.json
  COMMENT "viewer: npm packages from the lockfile")
add_custom_command(
  OUTPUT ${CLOTHMIX_VIEWER_PAGE_DIR}/index.html
  COMMAND ${CLOTHMIX_NPM} run --silent build -- --outDir ${CLOTHMIX_VIEWER_PAGE_DIR} --emptyOutDir
          --logLevel warn
  WORKING_DIRECTORY ${CLOTHMIX_VIEWER_SOURCE_DIR}
  DEPENDS ${PROJECT_BINARY_DIR}/viewer/npm-ci.stamp ${clothmix_viewer_sources}
          ${CLOTHMIX_VIEWER_SOURCE_DIR}/index.html ${CLOTHMIX_VIEWER_SOURCE_DIR}/vite.config.js
  COMMENT "viewer: building the page (vite)")
add_custom_target(clothmix_viewer_page ALL DEPENDS ${CLOTHMIX_VIEWER_PAGE_DIR}/index.html)
install(DIRECTORY ${CLOTHMIX_VIEWER_PAGE_DIR}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/clothmix/viewer)

clothmix_add_module(server
  SOURCES static_files.cpp protocol.cpp server.cpp session.cpp
  DEPS clothmix_app
  PRIVATE_LIBS PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json)
# Where `clothmix view` looks for the page when --viewer-dir is not given (static_files.hpp).
target_compile_definitions(clothmix_server PRIVATE
  CLOTHMIX_VIEWER_BUILD_DIR="${CLOTHMIX_VIEWER_PAGE_DIR}"
  CLOTHMIX_VIEWER_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/clothmix/viewer")
add_dependencies(clothmix_server clothmix_viewer_page)
