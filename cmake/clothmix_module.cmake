# clothmix_add_module(NAME SOURCES a.cpp ... [DEPS clothmix_x ...] [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# Declares the static library clothmix_NAME (alias clothmix::NAME). A module's dependencies are
# exactly what it declares here; its test executable links only it, so an undeclared dependency
# fails to link.
function(clothmix_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  set(target clothmix_${name})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(clothmix::${name} ALIAS ${target})
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_include_directories(${target}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
           $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON
                                             EXPORT_NAME ${name} OUTPUT_NAME clothmix_${name})
  clothmix_target_defaults(${target})
  set_property(GLOBAL APPEND PROPERTY CLOTHMIX_MODULE_TARGETS ${target})
endfunction()

# clothmix_add_test(NAME SOURCES a_test.cpp ... LIBS clothmix_x ...)
# One GoogleTest executable, discovered by ctest. Test data is passed as a compile definition.
function(clothmix_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE
    CLOTHMIX_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    CLOTHMIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  clothmix_target_defaults(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()
