# mnemo::agents — networks (nn/), and later buffers, DDPG / TD3 / PPO and the batched Mnemo
# operators. Depends on core/, reference/ and the Env interface only (ARCHITECTURE.md): no Ceres or
# NLopt here, they are oracles for the tests.
file(GLOB_RECURSE _mnemo_agents_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mnemo_agents STATIC ${_mnemo_agents_sources})
add_library(mnemo::agents ALIAS mnemo_agents)
target_include_directories(mnemo_agents PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mnemo_agents PUBLIC mnemo::core mnemo::reference mnemo::envs Eigen3::Eigen)
set_target_properties(mnemo_agents PROPERTIES POSITION_INDEPENDENT_CODE ON)
