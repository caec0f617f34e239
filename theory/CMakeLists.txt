# mnemo::theory — fixtures with known answers (tabular MDPs, Gaussian policy families, LQR,
# L-smooth functions), the claim checkers and the audit ledger of `mnemo audit`.
# Depends on reference/. Ceres and NLopt may be used here for cross-checks only.
#
# An OBJECT library: each claim checker registers itself from its own file at static
# initialisation (theory/claim.h), and object files, unlike archive members, are always linked.
file(GLOB _mnemo_theory_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mnemo_theory OBJECT ${_mnemo_theory_sources})
mnemo_unity(mnemo_theory)  # with MNEMO_UNITY_BUILD (cmake/MnemoUnity.cmake)
add_library(mnemo::theory ALIAS mnemo_theory)
target_include_directories(mnemo_theory PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mnemo_theory PUBLIC mnemo::reference Eigen3::Eigen Boost::headers
                      nlohmann_json::nlohmann_json fmt::fmt ${MNEMO_NLOPT})
