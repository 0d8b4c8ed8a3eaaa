clothmix_add_test(ica_tests
  SOURCES metrics_test.cpp whiten_test.cpp fastica_test.cpp
  LIBS clothmix_ica)

# Inputs for the `clothmix ica` end-to-end tests (tests/cli/ica.cmake); links io to write .npy.
add_executable(ica_cli_fixture cli_fixture.cpp)
target_link_libraries(ica_cli_fixture PRIVATE clothmix_ica clothmix_io)
target_include_directories(ica_cli_fixture PRIVATE ${PROJECT_SOURCE_DIR}/tests)
clothmix_target_defaults(ica_cli_fixture)
