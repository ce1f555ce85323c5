# Install and export, after Sophus: an umbrella target mocap::mocap, install(EXPORT), a build-tree
# export(), and a small config that finds the public dependencies again.
include(CMakePackageConfigHelpers)

get_property(module_targets GLOBAL PROPERTY MOCAP_MODULE_TARGETS)
install(TARGETS mocap ${module_targets} EXPORT mocapTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(MOCAP_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mocap)
install(EXPORT mocapTargets NAMESPACE mocap:: DESTINATION ${MOCAP_CMAKE_DIR})
export(EXPORT mocapTargets NAMESPACE mocap:: FILE ${PROJECT_BINARY_DIR}/mocapTargets.cmake)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/mocapConfig.cmake.in
  ${PROJECT_BINARY_DIR}/mocapConfig.cmake INSTALL_DESTINATION ${MOCAP_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mocapConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mocapConfig.cmake ${PROJECT_BINARY_DIR}/mocapConfigVersion.cmake
        DESTINATION ${MOCAP_CMAKE_DIR})
