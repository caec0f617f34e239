# mnemo::reference — the operators of the paper, one header/source pair per paper object.
# Depends on core/, Eigen and Boost.Math only (fmt for error messages).
file(GLOB _mnemo_reference_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mnemo_reference STATIC ${_mnemo_reference_sources})
mnemo_unity(mnemo_reference)  # with MNEMO_UNITY_BUILD (cmake/MnemoUnity.cmake)
add_library(mnemo::reference ALIAS mnemo_reference)
target_include_directories(mnemo_reference PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mnemo_reference PUBLIC mnemo::core Eigen3::Eigen Boost::headers PRIVATE fmt::fmt)
set_target_properties(mnemo_reference PROPERTIES POSITION_INDEPENDENT_CODE ON)
