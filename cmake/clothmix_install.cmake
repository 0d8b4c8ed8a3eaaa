include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

get_property(_clothmix_targets GLOBAL PROPERTY CLOTHMIX_MODULE_TARGETS)
install(TARGETS ${_clothmix_targets} clothmix EXPORT clothmixTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/generated/clothmix/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/clothmix)
install(EXPORT clothmixTargets NAMESPACE clothmix::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/clothmix)
configure_package_config_file(cmake/clothmixConfig.cmake.in
  ${PROJECT_BINARY_DIR}/clothmixConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/clothmix)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/clothmixConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/clothmixConfig.cmake
              ${PROJECT_BINARY_DIR}/clothmixConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/clothmix)
