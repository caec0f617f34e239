# Google Benchmark suites: figures go in the README, never in timed tests.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(_src IN LISTS _benches)
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(${_name} ${_src})
  if(_name MATCHES "^env")
    target_link_libraries(${_name} PRIVATE mnemo::envs benchmark::benchmark benchmark::benchmark_main)
  elseif(_name MATCHES "^oracle")
    target_link_libraries(${_name} PRIVATE mnemo_oracle mnemo::core benchmark::benchmark benchmark::benchmark_main)
  elseif(_name MATCHES "^(nn|mnemo|td3|ddpg|ppo|gru)")
    target_link_libraries(${_name} PRIVATE mnemo::agents benchmark::benchmark benchmark::benchmark_main)
  else()
    target_link_libraries(${_name} PRIVATE mnemo::reference benchmark::benchmark benchmark::benchmark_main)
  endif()
endforeach()
# mnemo_bench is the one executable of the agents' benchmarks: the Mnemo operators, the TD3 update
# the PPO minibatch step and Mnemo-π's share of a PPO iteration (td3_bench.cc, ppo_bench.cc,
# ppo_iteration_bench.cc, also built alone; the first two for the PyTorch comparison scripts).
target_sources(mnemo_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/td3_bench.cc
                                   ${CMAKE_CURRENT_SOURCE_DIR}/ppo_bench.cc
                                   ${CMAKE_CURRENT_SOURCE_DIR}/ppo_iteration_bench.cc)

# Optional: nn_bench with Eigen's products handed to OpenBLAS (EIGEN_USE_BLAS), to compare Eigen's
# own GEMM with OpenBLAS's at the TD3 update's shapes. Needs libopenblas (Debian libopenblas-dev);
# skipped when it is absent. agents/nn itself never uses BLAS.
find_library(MNEMO_OPENBLAS_LIBRARY NAMES openblas)
if(MNEMO_OPENBLAS_LIBRARY)
  add_executable(nn_bench_eigen_blas nn_bench.cc)
  target_compile_definitions(nn_bench_eigen_blas PRIVATE EIGEN_USE_BLAS MNEMO_BENCH_OPENBLAS)
  target_link_libraries(nn_bench_eigen_blas PRIVATE mnemo::agents benchmark::benchmark
                                                    benchmark::benchmark_main ${MNEMO_OPENBLAS_LIBRARY})
  message(STATUS "nn_bench_eigen_blas: Eigen products through ${MNEMO_OPENBLAS_LIBRARY}")
else()
  message(STATUS "libopenblas not found: nn_bench_eigen_blas skipped (Debian: libopenblas-dev)")
endif()
