# mnemo_test(NAME SOURCES a.cc [b.cc ...] LABELS layer|layer-slow [LINKS targets...] [ENV K=V...]
#            [TIMEOUT seconds] [NO_UNITY])
# One GoogleTest executable (a whole layer's tests), its tests discovered into ctest with the given
# label. Each test has a ceiling, so that a runaway check fails CI instead of hanging it: 300 s by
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
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES ${_props})
endfunction()

# The precompiled header every test executable reuses (it must be built with the same flags).
function(mnemo_test_pch_target)
  file(WRITE ${PROJECT_BINARY_DIR}/mnemo_test_pch.cc "// precompiled header carrier\n")
  add_library(mnemo_test_pch OBJECT ${PROJECT_BINARY_DIR}/mnemo_test_pch.cc)
  target_link_libraries(mnemo_test_pch PRIVATE GTest::gtest rapidcheck Eigen3::Eigen)
  target_precompile_headers(mnemo_test_pch PRIVATE
    <gtest/gtest.h> <rapidcheck.h> <Eigen/Dense> <string> <vector> <functional> <sstream>)
endfunction()
