# The viewer's tests: the page's logic in node's test runner (no display), and the end-to-end
# test of a real `clothmix view` in Debian's headless Chromium (label browser; needs
# /usr/bin/chromium and the viewer's npm packages, which the page build installs).
if(NOT TARGET clothmix_server)
  return()
endif()
find_program(CLOTHMIX_NODE node REQUIRED)
set(_viewer ${PROJECT_SOURCE_DIR}/viewer)

add_test(NAME viewer_logic COMMAND ${CLOTHMIX_NODE} --test ${_viewer}/test/)
set_tests_properties(viewer_logic PROPERTIES TIMEOUT 120)

add_test(NAME viewer_browser_e2e
         COMMAND ${CLOTHMIX_NODE} --test ${_viewer}/e2e/view.e2e.test.mjs
         WORKING_DIRECTORY ${_viewer})
set_tests_properties(viewer_browser_e2e PROPERTIES
  LABELS browser
  TIMEOUT 600
  ENVIRONMENT "CLOTHMIX=$<TARGET_FILE:clothmix_cli>;CLOTHMIX_VIEWER_DIR=${CLOTHMIX_VIEWER_PAGE_DIR}")
