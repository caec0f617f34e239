# `cmake --install`: the C++ package `mnemo` for find_package(mnemo), next to the `mnemo` binary
# (cli/CMakeLists.txt), its data (envs/, agents/) and the Python module (python/CMakeLists.txt).
#
#   <prefix>/include/core/*.h, <prefix>/include/reference/*.h   the public headers, included as
#                                                               "core/rng.h", "reference/sinkhorn.h"
#   <prefix>/<libdir>/libmnemo_core.a, libmnemo_reference.a     imported as mnemo::core, mnemo::reference
#   <prefix>/<libdir>/cmake/mnemo/                              mnemoConfig.cmake, mnemoConfigVersion.cmake,
#                                                               mnemoTargets*.cmake
#   <prefix>/bin/mnemo                                          imported as mnemo::mnemo
#   <prefix>/lib/python3/dist-packages/mnemo.<abi>.so           the Python module (when built)
#
# The targets' own install() rules are in core/ and reference/CMakeLists.txt; this file writes the
# package configuration around their export set, mnemoTargets. The consumer test is tests/install/.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(MNEMO_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/mnemo"
    CACHE STRING "Where `cmake --install` puts mnemoConfig.cmake (relative to the prefix)")
if(NOT DEFINED MNEMO_PYTHON_INSTALL_DIR)
  set(MNEMO_PYTHON_INSTALL_DIR "lib/python3/dist-packages")  # python/ not built: still documented
endif()

install(EXPORT mnemoTargets NAMESPACE mnemo:: DESTINATION ${MNEMO_INSTALL_CMAKEDIR})
configure_package_config_file(
  ${PROJECT_SOURCE_DIR}/cmake/mnemoConfig.cmake.in ${PROJECT_BINARY_DIR}/mnemoConfig.cmake
  INSTALL_DESTINATION ${MNEMO_INSTALL_CMAKEDIR}
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR MNEMO_PYTHON_INSTALL_DIR)
# 0.x: a minor version may change the API, so only the same minor version is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mnemoConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mnemoConfig.cmake ${PROJECT_BINARY_DIR}/mnemoConfigVersion.cmake
        DESTINATION ${MNEMO_INSTALL_CMAKEDIR})
