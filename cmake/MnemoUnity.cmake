# MNEMO_UNITY_BUILD (default OFF; ON in the presets `default` and `asan` of CMakePresets.json):
# compile the test executables, tests_properties, the libraries mnemo::reference, mnemo::theory,
# mnemo::envs, mnemo::agents, mnemo::experiments, the CLI's libraries and the `mnemo` executable as
# CMake unity builds — a handful of translation units per target, each #including a batch of its
# .cc files, so that the heavy headers (Eigen, nlohmann json, gtest, RapidCheck, MuJoCo) are parsed
# once per batch instead of once per file. This roughly halves the CPU time of a clean CI build. OFF by default so that a
# local incremental build stays fine-grained (one edited file recompiles one file).
#
# A unity batch is one translation unit: an anonymous-namespace helper, a file-scope
# `using namespace` or a #define in one .cc is visible in the next .cc of its batch. So helpers
# shared by several files live in a header (theory/claim_seed.h, tests/support/...), the others
# carry their file's name, and no .cc defines a macro it does not #undef.
#
# mnemo_unity(target [BATCH n]): at most n files per translation unit (default
# MNEMO_UNITY_BATCH_SIZE, 8: measured in the README). The files are spread evenly over
# ceil(files / n) batches, and over at least two when the target has two files or more, so that
# both cores of the CI machine get work. Call it after the target's sources are all added. A file
# that must stay alone gets SKIP_UNITY_BUILD_INCLUSION (agents/: the GEMM kernels, which define
# their ISA attribute macros, and the training loops); CMake leaves out by itself the files with
# their own COMPILE_OPTIONS or COMPILE_DEFINITIONS.
option(MNEMO_UNITY_BUILD "Unity (jumbo) builds of the test executables, the libraries and the mnemo executable" OFF)
set(MNEMO_UNITY_BATCH_SIZE 8 CACHE STRING "Default number of .cc files per unity translation unit")

function(mnemo_unity target)
  cmake_parse_arguments(ARG "" "BATCH" "" ${ARGN})
  if(NOT MNEMO_UNITY_BUILD)
    return()
  endif()
  if(NOT ARG_BATCH)
    set(ARG_BATCH ${MNEMO_UNITY_BATCH_SIZE})
  endif()
  if(NOT ARG_BATCH GREATER 0)
    message(FATAL_ERROR "mnemo_unity(${target}): BATCH must be a positive integer, got '${ARG_BATCH}'")
  endif()
  get_target_property(_sources ${target} SOURCES)
  list(FILTER _sources INCLUDE REGEX "\\.(cc|cpp|cxx)$")
  list(LENGTH _sources _n)
  math(EXPR _batches "(${_n} + ${ARG_BATCH} - 1) / ${ARG_BATCH}")
  if(_batches LESS 2)
    set(_batches 2)
  endif()
  math(EXPR _size "(${_n} + ${_batches} - 1) / ${_batches}")
  if(_size LESS 1)
    set(_size 1)
  endif()
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE BATCH
                                             UNITY_BUILD_BATCH_SIZE ${_size})
endfunction()
