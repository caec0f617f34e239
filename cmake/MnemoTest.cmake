# mnemo_test(NAME SOURCES a.cc [b.cc ...] LABELS layer|layer-slow [LINKS targets...] [ENV K=V...]
#            [TIMEOUT seconds] [NO_UNITY])
# One GoogleTest executable (a whole layer's tests), its tests discovered into ctest with the given
# label (or, with MNEMO_TEST_SHARDS, registered as a few shards: below). Each test has a ceiling, so that a runaway check fails CI instead of hanging it: 300 s by
# default, more only for executables labelled `<layer>-slow`. With MNEMO_UNITY_BUILD the
# executable is a unity build (cmake/MnemoUnity.cmake) unless NO_UNITY is given.
function(mnemo_test name)
  cmake_parse_arguments(ARG "NO_UNITY" "TIMEOUT" "SOURCES;LABELS;LINKS;ENV" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "mnemo_test(${name}): SOURCES is required")
  endif()
  if(NOT ARG_LABELS)
    message(FATAL_ERROR "mnemo_test(${name}): LABELS is required (reference, theory, properties, envs, agents, slow)")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  if(ARG_TIMEOUT GREATER 300 AND NOT ARG_LABELS MATCHES "slow|long")
    message(FATAL_ERROR "mnemo_test(${name}): a timeout over 300 s needs a `slow` or `long` label")
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINKS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    MNEMO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MNEMO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # gtest, Eigen and RapidCheck dominate the compile time of a test file: parse them once.
  target_precompile_headers(${name} REUSE_FROM mnemo_test_pch)
  if(NOT ARG_NO_UNITY)
    mnemo_unity(${name})
  endif()
  # One label: gtest_discover_tests (CMake 3.25) writes the properties into set_tests_properties
  # unquoted, so a second label would be read as a property name. ctest -L / -LE take regular
  # expressions, so a slow layer's label `theory-slow` matches both `-L theory` and `-LE slow`.
  list(LENGTH ARG_LABELS _n_labels)
  if(NOT _n_labels EQUAL 1)
    message(FATAL_ERROR "mnemo_test(${name}): exactly one label (e.g. theory or theory-slow)")
  endif()
  set(_props LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT})
  if(ARG_ENV)
    list(APPEND _props ENVIRONMENT "${ARG_ENV}")
  endif()
  if(MNEMO_TEST_SHARDS)
    list(LENGTH ARG_SOURCES _n_sources)
    math(EXPR _shards "(${_n_sources} + 2) / 3")
    mnemo_test_shards(${name} SHARDS ${_shards} LABEL ${ARG_LABELS} ENV ${ARG_ENV})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES ${_props})
  endif()
endfunction()

# MNEMO_TEST_SHARDS (ON in the `asan` preset): each test executable becomes a few ctest entries,
# GoogleTest shards (GTEST_TOTAL_SHARDS / GTEST_SHARD_INDEX) of about three test files' worth,
# instead of one entry per test. Under ASan + UBSan a process start costs ~0.25 s (the runtime
# registers and, at exit, scans some 50 MB of instrumented globals), more than a typical test runs:
# ~2100 starts were about half of the ASan pass's test time. The default preset keeps one process
# per test, which also shows that no test depends on another's leftovers.
option(MNEMO_TEST_SHARDS "One ctest entry per GoogleTest shard instead of per test (sanitizer passes)" OFF)

# mnemo_test_shards(exe SHARDS n LABEL label [ENV K=V...] [SUFFIX s] [FILTER gtest-filter]
#                   [SKIP_REGEX re])
# Entries "<exe><s>/shard:<i>of<n>"; a shard's ceiling is 900 s (it runs many tests). SKIP_REGEX
# reports a shard whose output matches as skipped (the GEMM paths a CPU lacks).
function(mnemo_test_shards name)
  cmake_parse_arguments(ARG "" "SHARDS;LABEL;SUFFIX;FILTER;SKIP_REGEX" "ENV" ${ARGN})
  if(NOT ARG_SHARDS GREATER 0)
    set(ARG_SHARDS 1)
  endif()
  if(NOT ARG_FILTER)
    set(ARG_FILTER "*")
  endif()
  math(EXPR _last "${ARG_SHARDS} - 1")
  foreach(_i RANGE 0 ${_last})
    set(_test "${name}${ARG_SUFFIX}/shard:${_i}of${ARG_SHARDS}")
    add_test(NAME ${_test} COMMAND ${name} --gtest_brief=1 --gtest_filter=${ARG_FILTER})
    set(_env "GTEST_TOTAL_SHARDS=${ARG_SHARDS}" "GTEST_SHARD_INDEX=${_i}" ${ARG_ENV})
    set_tests_properties(${_test} PROPERTIES LABELS "${ARG_LABEL}" TIMEOUT 900
      ENVIRONMENT "${_env}")
    if(ARG_SKIP_REGEX)
      set_tests_properties(${_test} PROPERTIES SKIP_REGULAR_EXPRESSION "${ARG_SKIP_REGEX}")
    endif()
  endforeach()
endfunction()

# The precompiled header every test executable reuses (it must be built with the same flags).
function(mnemo_test_pch_target)
  file(WRITE ${PROJECT_BINARY_DIR}/mnemo_test_pch.cc "// precompiled header carrier\n")
  add_library(mnemo_test_pch OBJECT ${PROJECT_BINARY_DIR}/mnemo_test_pch.cc)
  target_link_libraries(mnemo_test_pch PRIVATE GTest::gtest rapidcheck Eigen3::Eigen)
  target_precompile_headers(mnemo_test_pch PRIVATE
    <gtest/gtest.h> <rapidcheck.h> <Eigen/Dense> <string> <vector> <functional> <sstream>)
endfunction()
