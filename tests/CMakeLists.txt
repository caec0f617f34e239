# GoogleTest unit tests, mirroring the source tree: every tests/<layer>/*_test.cc goes into one
# executable per layer, `tests_<layer>`, labelled with its layer; files named *_slow_test.cc go into
# `tests_<layer>_slow` instead, labelled `<layer>-slow` (matched by both `-L <layer>` and
# `-LE slow`); files named *_long_test.cc (runs of many minutes: the MuJoCo learning checks) go into
# `tests_<layer>_long`, labelled `<layer>-long`, which CI does not run (the presets exclude the label;
# `ctest --preset long` runs them). One executable per layer rather than one per file: the link of ~80 executables used
# to cost more than compiling them.
#
# Skips: a test that cannot run its cross-check (POT missing, the mnemo binary missing) skips with a
# message in a local run and FAILS when MNEMO_NO_SKIP=1 (CI sets it; tests/support/testing.h).
# POT is called through /usr/bin/python3 (Debian python3-pot).
find_program(MNEMO_POT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
mnemo_test_pch_target()

# mnemo_layer_tests(layer [LINKS targets...] [DEPENDS targets...] [NO_UNITY])
# The slow executable is not defined at all in a sanitizer build (MNEMO_SANITIZE): the sanitizer
# passes do not run it. NO_UNITY keeps the layer out of MNEMO_UNITY_BUILD.
function(mnemo_layer_tests layer)
  cmake_parse_arguments(ARG "NO_UNITY" "" "LINKS;DEPENDS" ${ARGN})
  file(GLOB _all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cc)
  set(_fast "")
  set(_slow "")
  set(_long "")
  foreach(_src IN LISTS _all)
    if(_src MATCHES "_slow_test\\.cc$")
      list(APPEND _slow ${_src})
    elseif(_src MATCHES "_long_test\\.cc$")
      list(APPEND _long ${_src})
    else()
      list(APPEND _fast ${_src})
    endif()
  endforeach()
  set(_links ${ARG_LINKS} rapidcheck_gtest rapidcheck)
  set(_env "MNEMO_POT_PYTHON=${MNEMO_POT_PYTHON}")
  set(_unity "")
  if(ARG_NO_UNITY)
    set(_unity NO_UNITY)
  endif()
  if(_fast)
    mnemo_test(tests_${layer} SOURCES ${_fast} LABELS ${layer} LINKS ${_links} ENV ${_env} ${_unity})
    if(ARG_DEPENDS)
      add_dependencies(tests_${layer} ${ARG_DEPENDS})
    endif()
  endif()
  if(_slow AND MNEMO_SANITIZE STREQUAL "OFF")
    mnemo_test(tests_${layer}_slow SOURCES ${_slow} LABELS ${layer}-slow LINKS ${_links}
               ENV ${_env} TIMEOUT 1200 ${_unity})
    if(ARG_DEPENDS)
      add_dependencies(tests_${layer}_slow ${ARG_DEPENDS})
    endif()
  endif()
  if(_long AND MNEMO_SANITIZE STREQUAL "OFF")
    mnemo_test(tests_${layer}_long SOURCES ${_long} LABELS ${layer}-long LINKS ${_links}
               ENV ${_env} TIMEOUT 7200 ${_unity})
  endif()
endfunction()

mnemo_layer_tests(toolchain LINKS mnemo::core)
mnemo_layer_tests(reference LINKS mnemo::reference Ceres::ceres ${MNEMO_NLOPT})
mnemo_layer_tests(theory LINKS mnemo::theory)
mnemo_layer_tests(envs LINKS mnemo::envs)
# The threaded tests (the vector envs' pools, the registry's first use) in an executable of their own
# for the ThreadSanitizer pass (preset `tsan`), so that it builds two test files, not the whole layer.
if(MNEMO_SANITIZE STREQUAL "thread")
  mnemo_test(tests_envs_threaded
             SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/envs/vector_env_test.cc
                     ${CMAKE_CURRENT_SOURCE_DIR}/envs/registry_test.cc
                     ${CMAKE_CURRENT_SOURCE_DIR}/envs/mpe_vector_env_test.cc
             LABELS envs LINKS mnemo::envs NO_UNITY)
  # TD3's two-thread update (its worker thread and the hand-off between the two halves).
  mnemo_test(tests_agents_threaded SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/agents/td3_test.cc
             LABELS agents LINKS mnemo::agents Ceres::ceres rapidcheck_gtest rapidcheck NO_UNITY)
endif()
# Executables that link mnemo::envs only through another library see every id.
add_subdirectory(link)
mnemo_layer_tests(experiments LINKS mnemo::experiments)
# The CLI tests run the real `mnemo` binary: build it first.
mnemo_layer_tests(cli LINKS mnemo_oracle DEPENDS mnemo)
# A unity build too: a helper of one test file must not share a name with another's.
mnemo_layer_tests(agents LINKS mnemo::agents Ceres::ceres)
# agents/nn/gemm.h picks a GEMM kernel at run time: run the agents tests once more per path, forced by
# MNEMO_GEMM (the default entries above run the widest path the CPU has). A path the CPU lacks makes
# Gemm throw "MNEMO_GEMM: this CPU ... cannot run ..."; ctest reports those entries as skipped.
# Under the sanitizers the repetitions are there for the kernels' memory accesses, not the numbers:
# they run the suites that call Gemm (the GEMM tests themselves, the layers, the agents' updates)
# on the two narrower paths only (avx512 is the default entries' path on a CPU that has it).
set(_gemm_paths eigen avx2 avx512)
set(_gemm_filter "*")
if(NOT MNEMO_SANITIZE STREQUAL "OFF")
  set(_gemm_paths eigen avx2)
  set(_gemm_filter "Gemm*:Mlp*:ConvMlp*:Conv2d*:Gru*:LayerNorm*:TD3*:DDPG*:PPO*:Mappo*:Rmappo*")
endif()
foreach(_gemm_path IN LISTS _gemm_paths)
  if(MNEMO_TEST_SHARDS)
    mnemo_test_shards(tests_agents SHARDS 3 LABEL agents SUFFIX "/gemm:${_gemm_path}"
                      FILTER "${_gemm_filter}" ENV "MNEMO_GEMM=${_gemm_path}"
                      SKIP_REGEX "MNEMO_GEMM: this CPU")
  else()
    gtest_discover_tests(tests_agents TEST_SUFFIX "/gemm:${_gemm_path}" DISCOVERY_TIMEOUT 120
      TEST_FILTER "${_gemm_filter}"
      PROPERTIES LABELS agents TIMEOUT 300 ENVIRONMENT "MNEMO_GEMM=${_gemm_path}"
      SKIP_REGULAR_EXPRESSION "MNEMO_GEMM: this CPU")
  endif()
endforeach()
# Outside GoogleTest: the Python module's unittest suites, the installed package's consumer and the
# audit's standalone witness scripts.
add_subdirectory(python)
add_subdirectory(install)
add_subdirectory(witnesses)
