# Every dependency comes from a Debian 12 package (scripts/install-deps.sh). Package names and the
# Debian gotchas are in shared/anchors/libraries.md.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)        # Eigen3::Eigen
find_package(Boost 1.74 REQUIRED)                  # Boost::headers (Boost.Math, header-only)
find_package(nlohmann_json 3 REQUIRED)             # nlohmann_json::nlohmann_json
find_package(CLI11 REQUIRED)                       # CLI11::CLI11
find_package(fmt REQUIRED)                         # fmt::fmt
find_package(spdlog REQUIRED)                      # spdlog::spdlog
find_package(mujoco 2.2 REQUIRED)                  # mujoco::mujoco
find_package(box2d 2.4 REQUIRED)                   # box2d::box2d
find_package(Threads REQUIRED)                     # Threads::Threads (the vector env)
find_package(yaml-cpp 0.7 REQUIRED)                # yaml-cpp (0.7 names its target plainly; the
                                                   # training configs and presets, agents/train)

# MuJoCo 2.2.2 on Debian lists /usr/include/libqhull_r/ as an include directory even when
# libqhull-dev is absent; drop directories that do not exist so that generation never fails.
get_target_property(_mnemo_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
set(_mnemo_mj_inc_ok "")
foreach(_d IN LISTS _mnemo_mj_inc)
  if(EXISTS "${_d}")
    list(APPEND _mnemo_mj_inc_ok "${_d}")
  endif()
endforeach()
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mnemo_mj_inc_ok}")

# NLopt is an oracle for theory/'s cross-checks (the audit), tests and properties — never for
# reference/ or agents/. Debian ships it twice under one package name; HINTS pins the C++ one
# (libraries.md, gotcha 2).
find_package(NLopt 2.7 REQUIRED CONFIG HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx)
if(TARGET NLopt::nlopt_cxx)
  set(MNEMO_NLOPT NLopt::nlopt_cxx)
else()
  set(MNEMO_NLOPT NLopt::nlopt)
endif()

if(MNEMO_BUILD_TESTS)
  # Oracles: used by tests, properties and theory's cross-checks only, never by reference/ or agents/.
  find_package(Ceres 2.1 REQUIRED)                 # Ceres::ceres (static)
  find_package(rapidcheck REQUIRED)                # rapidcheck, rapidcheck_gtest (no version file)
  find_package(GTest 1.12 REQUIRED)                # GTest::gtest, GTest::gtest_main
endif()
if(MNEMO_BUILD_BENCHMARKS)
  find_package(benchmark 1.7 REQUIRED)             # benchmark::benchmark
endif()
