cmake_minimum_required(VERSION 3.25)
project(clothmix VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Directable cloth: simulation, ICA decomposition and motion mixing")

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(CLOTHMIX_TOP_LEVEL ON)
else()
  set(CLOTHMIX_TOP_LEVEL OFF)
endif()

option(CLOTHMIX_BUILD_TESTS "Build the GoogleTest suites" ${CLOTHMIX_TOP_LEVEL})
option(CLOTHMIX_BUILD_APPS "Build the clothmix command-line tool" ${CLOTHMIX_TOP_LEVEL})
option(CLOTHMIX_BUILD_BENCH "Build the Google Benchmark targets" ${CLOTHMIX_TOP_LEVEL})
option(CLOTHMIX_BUILD_VIEWER "Build the browser viewer and the view command" ${CLOTHMIX_TOP_LEVEL})
option(CLOTHMIX_WERROR "Treat compiler warnings as errors" OFF)
option(CLOTHMIX_ASSERT "Enable internal invariant checks (CLOTHMIX_ASSERT)" OFF)
option(CLOTHMIX_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The instruction set everything is compiled for (-march). The presets use x86-64-v3 (AVX2 + FMA:
# Eigen's vectorised products, FastICA's whitening and the re-synthesis about 2x faster than with
# the x86-64 baseline); empty = the compiler's default. One value for every target, so that all
# translation units instantiate Eigen alike. docs/conventions.md, "Instruction set".
set(CLOTHMIX_ARCH "" CACHE STRING
    "Instruction set to compile for (-march=...): x86-64-v3, x86-64, native, or empty for the compiler's default")
if(CLOTHMIX_ARCH)
  add_compile_options(-march=${CLOTHMIX_ARCH})
endif()

set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(clothmix_dependencies)
include(clothmix_warnings)
include(clothmix_module)

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/clothmix/version.hpp @ONLY)

# Library modules, in dependency order: core <- mesh <- {io, sim}; core <- ica; {ica, mesh} <- synth;
# everything <- app; app <- server (the viewer's local HTTP API). Each module's CMakeLists.txt declares its own sources and dependencies.
foreach(module core mesh io sim ica synth app server)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
  endif()
endforeach()

add_library(clothmix INTERFACE)
add_library(clothmix::clothmix ALIAS clothmix)
foreach(module core mesh io sim ica synth app server)
  if(TARGET clothmix_${module})
    target_link_libraries(clothmix INTERFACE clothmix_${module})
  endif()
endforeach()

if(CLOTHMIX_BUILD_APPS)
  add_subdirectory(apps/clothmix)
endif()

if(CLOTHMIX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(CLOTHMIX_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

include(clothmix_install)
