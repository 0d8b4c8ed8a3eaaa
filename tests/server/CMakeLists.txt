# The viewer's HTTP server: path safety, wire formats, the server over a fake backend, and the
# mixing session on tiny motions. Built only with CLOTHMIX_BUILD_VIEWER.
if(NOT TARGET clothmix_server)
  return()
endif()
clothmix_add_test(server_tests
  SOURCES static_files_test.cpp protocol_test.cpp server_test.cpp session_test.cpp
  LIBS clothmix_server nlohmann_json::nlohmann_json)
