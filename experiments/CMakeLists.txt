# mnemo::experiments — suites (YAML), the runner that drives `mnemo train` processes, the
# statistics and the report with its figures. Reads agents/train's result files (CSV, config.yaml),
# never agents' internals (ARCHITECTURE.md).
file(GLOB_RECURSE _mnemo_experiments_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mnemo_experiments STATIC ${_mnemo_experiments_sources})
add_library(mnemo::experiments ALIAS mnemo_experiments)
target_include_directories(mnemo_experiments PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mnemo_experiments PUBLIC mnemo::core yaml-cpp Boost::headers fmt::fmt
                                                nlohmann_json::nlohmann_json)
mnemo_unity(mnemo_experiments)  # with MNEMO_UNITY_BUILD (cmake/MnemoUnity.cmake)
