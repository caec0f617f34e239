# mnemo::agents — networks (nn/), and later buffers, DDPG / TD3 / PPO and the batched Mnemo
# operators. Depends on core/, reference/ and the Env interface only (ARCHITECTURE.md): no Ceres or
# NLopt here, they are oracles for the tests.
file(GLOB_RECURSE _mnemo_agents_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mnemo_agents STATIC ${_mnemo_agents_sources})
add_library(mnemo::agents ALIAS mnemo_agents)
target_include_directories(mnemo_agents PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mnemo_agents PUBLIC mnemo::core mnemo::reference mnemo::envs Eigen3::Eigen
                      yaml-cpp Boost::headers)
set_target_properties(mnemo_agents PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The per-task presets (agents/train/presets/*.yaml), found by PresetsDir() after
# $MNEMO_PRESETS_DIR: the installed copy <prefix>/share/mnemo/presets (relative to the running
# executable, as envs/ finds the MuJoCo assets), then the source tree (compiled in).
include(GNUInstallDirs)
set(_mnemo_presets_install_dir ${CMAKE_INSTALL_DATADIR}/mnemo/presets)
file(RELATIVE_PATH _mnemo_presets_from_bin ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${_mnemo_presets_install_dir})
target_compile_definitions(mnemo_agents PRIVATE
  MNEMO_PRESETS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/train/presets"
  MNEMO_PRESETS_FROM_BIN="${_mnemo_presets_from_bin}")
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/train/presets/
        DESTINATION ${_mnemo_presets_install_dir} FILES_MATCHING PATTERN "*.yaml")

# The element-wise update loops are vectorised per ISA level (target_clones, elementwise.h):
# errno-free sqrt and the dynamic cost model let GCC vectorise them at -O2 (neither changes a
# result); -ffp-contract=off keeps GCC from fusing a·b + c in the AVX clones, which would.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/nn/elementwise.cc
                            ${CMAKE_CURRENT_SOURCE_DIR}/mnemo/selection_loops.cc PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno;-fvect-cost-model=dynamic;-ffp-contract=off")
# Under the sanitizers the loops stay single-ISA: an ifunc resolver runs before the sanitizer
# runtime is initialised, and the instrumented resolver crashes ThreadSanitizer at start-up.
if(NOT MNEMO_SANITIZE STREQUAL "OFF")
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/nn/elementwise.cc
                      ${CMAKE_CURRENT_SOURCE_DIR}/mnemo/selection_loops.cc APPEND PROPERTY
               COMPILE_DEFINITIONS MNEMO_NO_ISA_CLONES)
endif()

# Unity batches (cmake/MnemoUnity.cmake) for all but
# - the GEMM kernels: each defines its MNEMO_GEMM_* attribute macros for gemm_blocked_impl.h and is
#   compiled for its own ISA level;
# - the three training loops, whose file-local helpers (LoopState, ProgressHeader, ...) share
#   names and which each say `using namespace run_files`.
# (CMake keeps the files with COMPILE_OPTIONS above out of the batches by itself.)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/nn/gemm_kernels_avx2.cc
                            ${CMAKE_CURRENT_SOURCE_DIR}/nn/gemm_kernels_avx512.cc
                            ${CMAKE_CURRENT_SOURCE_DIR}/train/trainer.cc
                            ${CMAKE_CURRENT_SOURCE_DIR}/train/on_policy_trainer.cc
                            ${CMAKE_CURRENT_SOURCE_DIR}/train/mappo_trainer.cc PROPERTIES
  SKIP_UNITY_BUILD_INCLUSION ON)
mnemo_unity(mnemo_agents)
