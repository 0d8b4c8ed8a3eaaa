# The clothmix command-line tool: main.cpp parses and dispatches, one cmd_<verb>.cpp per
# sub-command, cli_support.cpp maps exceptions to exit codes and prints progress.
set(CLOTHMIX_CLI_SOURCES
  main.cpp cli_support.cpp
  cmd_info.cpp cmd_convert.cpp
  cmd_simulate.cpp
  cmd_ica.cpp
  cmd_decompose.cpp cmd_blend.cpp cmd_generate.cpp cmd_demo.cpp
  cmd_view.cpp
  cpu_check.cpp)
add_executable(clothmix_cli ${CLOTHMIX_CLI_SOURCES})
# cpu_check.cpp runs before anything built for CLOTHMIX_ARCH, so it is built for the baseline.
if(CLOTHMIX_ARCH MATCHES "^x86-64-v[234]$")
  set_source_files_properties(cpu_check.cpp PROPERTIES
    COMPILE_OPTIONS "-march=x86-64"
    COMPILE_DEFINITIONS "CLOTHMIX_REQUIRED_ISA=\"${CLOTHMIX_ARCH}\"")
endif()
set_target_properties(clothmix_cli PROPERTIES OUTPUT_NAME clothmix
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(clothmix_cli PRIVATE clothmix::clothmix CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(clothmix_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(clothmix_cli PRIVATE
  CLOTHMIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
clothmix_target_defaults(clothmix_cli)
install(TARGETS clothmix_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET clothmix_server)
  target_link_libraries(clothmix_cli PRIVATE clothmix_server)
  target_compile_definitions(clothmix_cli PRIVATE CLOTHMIX_HAVE_SERVER=1)
endif()
