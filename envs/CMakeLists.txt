# mnemo::envs — the Env interface, spaces, options, registry, wrappers, the vector env and the
# Gymnasium-faithful tasks (mujoco/, box2d/, classic/), MinAtar's five games (minatar/) and the
# multi-agent particle world (mpe/).
# Depends on core/, MuJoCo and Box2D only, never on reference/ or agents/. A static library: the
# tasks are registered explicitly (builtin_envs.h), so no object needs to be linked whole.
file(GLOB _mnemo_envs_sources CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/wrappers/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/mujoco/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/box2d/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/classic/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/minatar/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/mpe/*.cc)
add_library(mnemo_envs STATIC ${_mnemo_envs_sources})
mnemo_unity(mnemo_envs)  # with MNEMO_UNITY_BUILD (cmake/MnemoUnity.cmake)
add_library(mnemo::envs ALIAS mnemo_envs)
target_include_directories(mnemo_envs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mnemo_envs PUBLIC mnemo::core mujoco::mujoco box2d::box2d Eigen3::Eigen Threads::Threads)
# Where MujocoAssetsDir() looks for the MJCF files, after $MNEMO_ASSETS_DIR: the installed copy
# (<prefix>/share/mnemo/mujoco, found relative to the running executable, so an installed binary
# works from any prefix), then the source tree (a binary run from its build folder).
include(GNUInstallDirs)
set(_mnemo_assets_install_dir ${CMAKE_INSTALL_DATADIR}/mnemo/mujoco)
file(RELATIVE_PATH _mnemo_assets_from_bin ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${_mnemo_assets_install_dir})
target_compile_definitions(mnemo_envs PRIVATE
  MNEMO_MUJOCO_ASSETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/mujoco/assets"
  MNEMO_MUJOCO_ASSETS_FROM_BIN="${_mnemo_assets_from_bin}")
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/mujoco/assets/
        DESTINATION ${_mnemo_assets_install_dir} FILES_MATCHING PATTERN "*.xml")
