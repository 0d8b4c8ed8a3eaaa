clothmix_add_test(sim_tests
  SOURCES block_product_test.cpp energies_test.cpp friction_test.cpp mpcg_test.cpp scene_test.cpp
    simulator_test.cpp self_collision_test.cpp
  LIBS clothmix_sim nlohmann_json::nlohmann_json)
# The shipped scenes end to end: seconds in release, minutes under ASan, hence label `slow`.
add_executable(sim_scene_tests scenes_test.cpp)
target_link_libraries(sim_scene_tests PRIVATE clothmix_sim nlohmann_json::nlohmann_json GTest::gtest
                                              GTest::gtest_main)
target_compile_definitions(sim_scene_tests PRIVATE CLOTHMIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
clothmix_target_defaults(sim_scene_tests)
add_test(NAME sim_scene_tests COMMAND sim_scene_tests)
set_tests_properties(sim_scene_tests PROPERTIES LABELS slow TIMEOUT 600)
