# mnemo::core — the ground floor every layer shares: the one Rng type and its distributions, the
# error tiers (InvalidArgument, SimulationError, MNEMO_CHECK, the Require* validators) and float32
# rounding. Depends on Eigen only.
file(GLOB _mnemo_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mnemo_core STATIC ${_mnemo_core_sources})
add_library(mnemo::core ALIAS mnemo_core)
target_include_directories(mnemo_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mnemo_core PUBLIC Eigen3::Eigen)
set_target_properties(mnemo_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
