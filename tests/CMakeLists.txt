# GoogleTest unit tests, mirroring the source tree: every tests/<layer>/*_test.cc goes into one
# executable per layer, `tests_<layer>`, labelled with its layer; files named *_slow_test.cc go into
# `tests_<layer>_slow` instead, labelled `<layer>-slow` (matched by both `-L <layer>` and
# `-LE slow`). One executable per layer rather than one per file: the link of ~80 executables used
# to cost more than compiling them.
#
# Skips: a test that cannot run its cross-check (POT missing, the mnemo binary missing) skips with a
# message in a local run and FAILS when MNEMO_NO_SKIP=1 (CI sets it; tests/support/testing.h).
# POT is called through /usr/bin/python3 (Debian python3-pot).
find_program(MNEMO_POT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
mnemo_test_pch_target()

function(mnemo_layer_tests layer)
  cmake_parse_arguments(ARG "" "" "LINKS;DEPENDS" ${ARGN})
  file(GLOB _all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cc)
  set(_fast "")
  set(_slow "")
  foreach(_src IN LISTS _all)
    if(_src MATCHES "_slow_test\\.cc$")
      list(APPEND _slow ${_src})
    else()
      list(APPEND _fast ${_src})
    endif()
  endforeach()
  set(_links ${ARG_LINKS} rapidcheck_gtest rapidcheck)
  set(_env "MNEMO_POT_PYTHON=${MNEMO_POT_PYTHON}")
  if(_fast)
    mnemo_test(tests_${layer} SOURCES ${_fast} LABELS ${layer} LINKS ${_links} ENV ${_env})
    if(ARG_DEPENDS)
      add_dependencies(tests_${layer} ${ARG_DEPENDS})
    endif()
  endif()
  if(_slow)
    mnemo_test(tests_${layer}_slow SOURCES ${_slow} LABELS ${layer}-slow LINKS ${_links}
               ENV ${_env} TIMEOUT 1200)
    if(ARG_DEPENDS)
      add_dependencies(tests_${layer}_slow ${ARG_DEPENDS})
    endif()
  endif()
endfunction()

mnemo_layer_tests(toolchain LINKS mnemo::core)
mnemo_layer_tests(reference LINKS mnemo::reference Ceres::ceres ${MNEMO_NLOPT})
mnemo_layer_tests(theory LINKS mnemo::theory)
mnemo_layer_tests(envs LINKS mnemo::envs)
# The threaded tests (the vector env's pool, the registry's first use) in an executable of their own
# for the ThreadSanitizer pass (preset `tsan`), so that it builds two test files, not the whole layer.
if(MNEMO_SANITIZE STREQUAL "thread")
  mnemo_test(tests_envs_threaded
             SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/envs/vector_env_test.cc
                     ${CMAKE_CURRENT_SOURCE_DIR}/envs/registry_test.cc
             LABELS envs LINKS mnemo::envs)
endif()
# Executables that link mnemo::envs only through another library see every id.
add_subdirectory(link)
# The CLI tests run the real `mnemo` binary: build it first.
mnemo_layer_tests(cli LINKS mnemo_oracle DEPENDS mnemo)
mnemo_layer_tests(agents LINKS mnemo::agents Ceres::ceres)
# agents/nn/gemm.h picks a GEMM kernel at run time: run the agents tests once more per path, forced by
# MNEMO_GEMM (the default entries above run the widest path the CPU has). A path the CPU lacks makes
# Gemm throw "MNEMO_GEMM: this CPU ... cannot run ..."; ctest reports those entries as skipped.
foreach(_gemm_path eigen avx2 avx512)
  gtest_discover_tests(tests_agents TEST_SUFFIX "/gemm:${_gemm_path}" DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS agents TIMEOUT 300 ENVIRONMENT "MNEMO_GEMM=${_gemm_path}"
    SKIP_REGULAR_EXPRESSION "MNEMO_GEMM: this CPU")
endforeach()
