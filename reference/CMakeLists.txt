# mnemo::reference — the operators of the paper, one header/source pair per paper object.
# Depends on core/, Eigen and Boost.Math only (fmt for error messages).
file(GLOB _mnemo_reference_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mnemo_reference STATIC ${_mnemo_reference_sources})
mnemo_unity(mnemo_reference)  # with MNEMO_UNITY_BUILD (cmake/MnemoUnity.cmake)
add_library(mnemo::reference ALIAS mnemo_reference)
target_include_directories(mnemo_reference PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(mnemo_reference PUBLIC mnemo::core Eigen3::Eigen Boost::headers PRIVATE fmt::fmt)
set_target_properties(mnemo_reference PROPERTIES POSITION_INDEPENDENT_CODE ON)

# `cmake --install` (cmake/MnemoInstall.cmake): the headers as <prefix>/include/reference/*.h, the
# library as the imported target mnemo::reference of find_package(mnemo).
include(GNUInstallDirs)
set_target_properties(mnemo_reference PROPERTIES EXPORT_NAME reference)
install(TARGETS mnemo_reference EXPORT mnemoTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
file(GLOB _mnemo_reference_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
install(FILES ${_mnemo_reference_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/reference)
