cmake_minimum_required(VERSION 3.18)
project(mnemo VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Reference testbed for the Mnemo operators (Mnemo-G, Mnemo-pi)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MNEMO_BUILD_TESTS "Build the GoogleTest / RapidCheck suites" ON)
option(MNEMO_BUILD_BENCHMARKS "Build the Google Benchmark suites" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(MnemoWarnings)
include(MnemoSanitizers)
include(MnemoUnity)
include(MnemoDependencies)

if(MNEMO_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  include(MnemoTest)
endif()

# Layers, in dependency order (arrows point down only: see ARCHITECTURE.md).
add_subdirectory(core)
add_subdirectory(reference)
add_subdirectory(theory)
add_subdirectory(envs)
add_subdirectory(agents)
add_subdirectory(experiments)
add_subdirectory(cli)
# The Python module over the oracle's ops (pybind11, built when Python and pybind11 are found).
add_subdirectory(python)
# The oracle's libFuzzer target (a clang build, scripts/fuzz.sh) and its corpus replay.
add_subdirectory(fuzz)

if(MNEMO_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(properties)
endif()
if(MNEMO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Installation: `cmake --install` writes the package of find_package(mnemo) (mnemo::core,
# mnemo::reference, mnemo::mnemo) around the install() rules of core/, reference/, cli/ and
# python/ (cmake/MnemoInstall.cmake; its consumer test is tests/install/; docs/python.md).
include(MnemoInstall)
