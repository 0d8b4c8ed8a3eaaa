# Every dependency comes from Debian 12's packages, found with find_package. Nothing is
# downloaded. A missing one stops configuration naming the package to install.

macro(clothmix_require package debian)
  find_package(${package} ${ARGN} QUIET)
  if(NOT ${package}_FOUND)
    message(FATAL_ERROR
      "clothmix needs ${package}. On Debian 12 install it with:\n"
      "  sudo apt-get install -y ${debian}\n"
      "(scripts/install-deps.sh installs every package the build and the tests use.)")
  endif()
endmacro()

clothmix_require(Eigen3 libeigen3-dev 3.4 NO_MODULE)
clothmix_require(fmt libfmt-dev)
clothmix_require(nlohmann_json nlohmann-json3-dev)
clothmix_require(toml11 libtoml11-dev)
clothmix_require(tinyobjloader libtinyobjloader-dev)
clothmix_require(TinyGLTF libtinygltf-dev)
clothmix_require(Threads libc6-dev)
if(CLOTHMIX_BUILD_APPS)
  clothmix_require(CLI11 libcli11-dev)
endif()
if(CLOTHMIX_BUILD_TESTS)
  clothmix_require(GTest "libgtest-dev libgmock-dev")
endif()
if(CLOTHMIX_BUILD_BENCH)
  clothmix_require(benchmark libbenchmark-dev)
endif()
if(CLOTHMIX_BUILD_VIEWER)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(CPPHTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
  endif()
  if(NOT CPPHTTPLIB_FOUND)
    message(FATAL_ERROR
      "clothmix's viewer server needs cpp-httplib. On Debian 12 install it with:\n"
      "  sudo apt-get install -y libcpp-httplib-dev pkg-config\n"
      "or configure with -DCLOTHMIX_BUILD_VIEWER=OFF.")
  endif()
endif()
