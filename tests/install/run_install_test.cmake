# cmake -DBUILD_DIR=... -DWORK_DIR=... -DCONSUMER_DIR=... -DCXX_COMPILER=... -DGENERATOR=...
#       [-DLAUNCHER=ccache] [-DPYTHON=/usr/bin/python3] -P run_install_test.cmake
#
# Installs the build into WORK_DIR/prefix (`cmake --install`), then, from the installed tree only:
# 1. configures, builds and runs tests/install/consumer (find_package(mnemo) + mnemo::reference)
#    and checks its output: W_2² of N(0.5, 2²) and N(−1, 0.75²) is (0.5 + 1)² + (2 − 0.75)² =
#    2.25 + 1.5625 = 3.8125 (exact in binary floating point, so printed exactly by %.17g), and a
#    negative std raises mnemo::InvalidArgument naming the std;
# 2. runs the installed `mnemo oracle` on the same W_2² request;
# 3. imports the installed Python module (PYTHON given) with PYTHONPATH = the installed
#    dist-packages directory, checks it is that file, and asks it the same W_2².
cmake_minimum_required(VERSION 3.18)
foreach(var BUILD_DIR WORK_DIR CONSUMER_DIR CXX_COMPILER GENERATOR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_install_test.cmake: -D${var}=... is required")
  endif()
endforeach()

function(run_checked what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
set(consumer_build ${WORK_DIR}/consumer-build)
file(REMOVE_RECURSE ${prefix} ${consumer_build})

run_checked("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f include/core/rng.h include/reference/gaussian_prox.h bin/mnemo)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${prefix}/${f}")
  endif()
endforeach()
file(GLOB_RECURSE configs ${prefix}/*/mnemoConfig.cmake)
if(NOT configs)
  message(FATAL_ERROR "no mnemoConfig.cmake under ${prefix}")
endif()

# 1. The consumer, against the installed package only.
set(configure_args -S ${CONSUMER_DIR} -B ${consumer_build} -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_PREFIX_PATH=${prefix})
if(LAUNCHER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
run_checked("configuring the consumer" ${CMAKE_COMMAND} ${configure_args})
string(REGEX MATCH "mnemo_DIR=([^\n]*)" _ "${run_output}")
if(NOT CMAKE_MATCH_1 MATCHES "^${prefix}/")
  message(FATAL_ERROR "the consumer found mnemo at '${CMAKE_MATCH_1}', not under ${prefix}")
endif()
run_checked("building the consumer" ${CMAKE_COMMAND} --build ${consumer_build})
run_checked("running the consumer" ${consumer_build}/consumer)
if(NOT run_output MATCHES "(^|\n)w2_squared 3.8125\n")
  message(FATAL_ERROR "consumer: expected 'w2_squared 3.8125', got:\n${run_output}")
endif()
if(NOT run_output MATCHES "\ninvalid_argument [^\n]*std[^\n]*must be > 0")
  message(FATAL_ERROR "consumer: expected an InvalidArgument naming the std, got:\n${run_output}")
endif()
message(STATUS "consumer: ${run_output}")

# 2. The installed executable.
file(WRITE ${WORK_DIR}/w2_request.jsonl
     "{\"id\":1,\"op\":\"gaussian_w2\",\"mean_a\":[0.5],\"std_a\":[2],\"mean_b\":[-1],\"std_b\":[0.75]}\n")
run_checked("the installed mnemo oracle" ${prefix}/bin/mnemo oracle --input ${WORK_DIR}/w2_request.jsonl)
if(NOT run_output STREQUAL "{\"id\":1,\"ok\":true,\"w2_squared\":3.8125}\n")
  message(FATAL_ERROR "installed mnemo oracle: got ${run_output}")
endif()

# 3. The installed Python module.
if(PYTHON)
  file(GLOB modules ${prefix}/lib/python3/dist-packages/mnemo*.so)
  if(NOT modules)
    message(FATAL_ERROR "the Python module is not in ${prefix}/lib/python3/dist-packages")
  endif()
  file(WRITE ${WORK_DIR}/import_check.py
       "import os\n"
       "import mnemo\n"
       "where = os.path.dirname(mnemo.__file__)\n"
       "assert where == '${prefix}/lib/python3/dist-packages', where\n"
       "print(mnemo.__version__, repr(mnemo.gaussian_w2([0.5], [2.0], [-1.0], [0.75])['w2_squared']))\n")
  run_checked("importing the installed Python module"
              ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/lib/python3/dist-packages PYTHONNOUSERSITE=1
              ${PYTHON} -B ${WORK_DIR}/import_check.py)
  if(NOT run_output MATCHES " 3.8125\n$")
    message(FATAL_ERROR "installed Python module: got ${run_output}")
  endif()
  message(STATUS "python: ${run_output}")
endif()
