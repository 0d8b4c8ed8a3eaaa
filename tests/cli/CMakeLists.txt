# End-to-end CLI tests: each part (tests/cli/<topic>.cmake) adds tests that run the built
# `clothmix` executable (target clothmix_cli) and check exit codes, messages and outputs.
file(GLOB clothmix_cli_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(part ${clothmix_cli_parts})
  include(${part})
endforeach()
