# Tests of the app module; each part (tests/app/<topic>.cmake) adds its own executable.
file(GLOB clothmix_app_test_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(part ${clothmix_app_test_parts})
  include(${part})
endforeach()
