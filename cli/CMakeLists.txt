# The `mnemo` command: one directory per subcommand (cli/<name>/command.{h,cc}).
include(GNUInstallDirs)

# What every subcommand shares: checked, atomic output files and argument helpers (cli/common/).
file(GLOB _mnemo_cli_common_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cc)
add_library(mnemo_cli_common STATIC ${_mnemo_cli_common_sources})
target_include_directories(mnemo_cli_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mnemo_cli_common PUBLIC mnemo::core PRIVATE fmt::fmt CLI11::CLI11)
# PIC: the oracle links it into the Python module (python/); in a unity batch any symbol pulls in
# the whole batch's object.
set_target_properties(mnemo_cli_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The oracle's request handling is a library of its own (mnemo_oracle) so that tests can drive it
# line by line without a process. agents/ gives it the batched float32 kernels of `--backend fast`.
file(GLOB _mnemo_oracle_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/oracle/*.cc)
add_library(mnemo_oracle STATIC ${_mnemo_oracle_sources})
target_include_directories(mnemo_oracle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mnemo_oracle PUBLIC mnemo::reference nlohmann_json::nlohmann_json
                      PRIVATE mnemo::agents mnemo_cli_common fmt::fmt CLI11::CLI11)
# Reported by `mnemo --version` and by the oracle's `ops` op.
target_compile_definitions(mnemo_oracle PRIVATE MNEMO_VERSION="${PROJECT_VERSION}")
# PIC (as mnemo::core and mnemo::reference): the Python module (python/) links it into a .so.
set_target_properties(mnemo_oracle PROPERTIES POSITION_INDEPENDENT_CODE ON)

# `mnemo audit`: the claim checkers of theory/ (an OBJECT library, linked whole).
file(GLOB _mnemo_audit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/audit/*.cc)

# `mnemo env`: the registry of envs/ (an OBJECT library, linked whole).
file(GLOB _mnemo_env_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/env/*.cc)

# `mnemo train` / `mnemo eval`: the training loop of agents/train/.
file(GLOB _mnemo_train_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/train/*.cc)

# `mnemo experiment`: suites, runner and report of experiments/.
file(GLOB _mnemo_experiment_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/experiment/*.cc)

add_executable(mnemo main.cc ${_mnemo_audit_sources} ${_mnemo_env_sources} ${_mnemo_train_sources}
               ${_mnemo_experiment_sources})
# config.yaml of a training run records the revision the build was configured from.
find_package(Git QUIET)
set(MNEMO_GIT_REVISION "unknown")
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} describe --always --dirty
                  OUTPUT_VARIABLE MNEMO_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                  ERROR_QUIET)
endif()
# Only on the file that reads it: a source with its own definitions stays out of the unity batches.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/train/command.cc PROPERTIES
  COMPILE_DEFINITIONS "MNEMO_GIT_REVISION=\"${MNEMO_GIT_REVISION}\"")
target_link_libraries(mnemo PRIVATE mnemo_oracle mnemo_cli_common mnemo::theory mnemo::envs mnemo::agents
                      mnemo::experiments CLI11::CLI11 fmt::fmt
                      spdlog::spdlog nlohmann_json::nlohmann_json)

# `cmake --install`: the binary in <prefix>/bin, the MuJoCo assets in <prefix>/share/mnemo/mujoco
# (envs/CMakeLists.txt), where the installed binary looks for them (MujocoAssetsDir()).
# The executable is also in the export set of find_package(mnemo), as mnemo::mnemo.
install(TARGETS mnemo EXPORT mnemoTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Unity batches with MNEMO_UNITY_BUILD (cmake/MnemoUnity.cmake): the headers the subcommands share
# (CLI11, nlohmann json, fmt, Eigen) parsed once per batch.
mnemo_unity(mnemo_cli_common)
mnemo_unity(mnemo_oracle)
mnemo_unity(mnemo)
