# Installs the core library, its headers and a CMake package, so that
# out-of-tree plugins can do find_package(ibrflow) + ibrflow_add_plugin().
include(CMakePackageConfigHelpers)
install(TARGETS ibrflow_core EXPORT ibrflowTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/framework/include/ibrflow
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(IBRFLOW_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ibrflow)
install(EXPORT ibrflowTargets NAMESPACE ibrflow:: DESTINATION ${IBRFLOW_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/framework/cmake/ibrflowConfig.cmake.in
  ${PROJECT_BINARY_DIR}/ibrflowConfig.cmake INSTALL_DESTINATION ${IBRFLOW_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ibrflowConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ibrflowConfig.cmake
  ${PROJECT_BINARY_DIR}/ibrflowConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/framework/cmake/IbrflowPlugin.cmake
  DESTINATION ${IBRFLOW_CMAKE_DIR})
