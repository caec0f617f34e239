# mnemo::core — the ground floor every layer shares: the one Rng type and its distributions, the
# error tiers (InvalidArgument, SimulationError, MNEMO_CHECK, the Require* validators) and float32
# rounding. Depends on Eigen only.
file(GLOB _mnemo_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mnemo_core STATIC ${_mnemo_core_sources})
add_library(mnemo::core ALIAS mnemo_core)
target_include_directories(mnemo_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(mnemo_core PUBLIC Eigen3::Eigen)
set_target_properties(mnemo_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# `cmake --install` (cmake/MnemoInstall.cmake): the headers as <prefix>/include/core/*.h, the
# library as the imported target mnemo::core of find_package(mnemo).
include(GNUInstallDirs)
set_target_properties(mnemo_core PROPERTIES EXPORT_NAME core)
install(TARGETS mnemo_core EXPORT mnemoTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
file(GLOB _mnemo_core_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
install(FILES ${_mnemo_core_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/core)
