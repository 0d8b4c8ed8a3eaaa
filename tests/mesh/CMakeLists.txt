clothmix_add_test(mesh_tests
  SOURCES topology_test.cpp grid_test.cpp measures_test.cpp motion_test.cpp
  LIBS clothmix_mesh)
