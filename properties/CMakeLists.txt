# RapidCheck properties, one file per claim or law (<claim>_prop.cc), all in one executable
# `tests_properties`, label `properties`.
# CI depth: scripts/test.sh sets RC_PARAMS="seed=… max_success=100" unless RC_PARAMS is set.
# Deep mode (local): RC_PARAMS="max_success=5000" ctest --preset default -L properties.
file(GLOB _props CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_prop.cc)
mnemo_test(tests_properties SOURCES ${_props} LABELS properties
           LINKS mnemo::theory rapidcheck_gtest rapidcheck Ceres::ceres ${MNEMO_NLOPT})
