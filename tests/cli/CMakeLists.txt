# End-to-end CLI tests: each part (tests/cli/<topic>.cmake) adds tests that run the built
# `clothmix` executable (target clothmix_cli) and check exit codes, messages and outputs.
# Scripts that tests run with `cmake -P` end in _check.cmake and are not parts.
file(GLOB clothmix_cli_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(FILTER clothmix_cli_parts EXCLUDE REGEX "_check\\.cmake$")
foreach(part ${clothmix_cli_parts})
  include(${part})
endforeach()
