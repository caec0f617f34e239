# The installed package: `cmake --install` into a prefix inside the build tree, then a project
# outside the tree (consumer/) finds it with find_package(mnemo), builds against mnemo::reference
# and runs; the installed `mnemo` and Python module are run too (run_install_test.cmake). Label
# `cli`, ~20 s (one consumer file). Not in sanitizer builds: the consumer is built without the
# sanitizer flags and the Python module is not built there.
if(NOT MNEMO_SANITIZE STREQUAL "OFF")
  return()
endif()
set(_python_args "")
if(TARGET mnemo_python)
  set(_python_args -DPYTHON=${MNEMO_PYTHON_EXECUTABLE})
endif()
set(_launcher_args "")
if(CMAKE_CXX_COMPILER_LAUNCHER)
  set(_launcher_args -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
endif()
add_test(NAME install.find_package_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install-test
                 -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -DGENERATOR=${CMAKE_GENERATOR}
                 ${_launcher_args} ${_python_args}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_install_test.cmake)
set_tests_properties(install.find_package_consumer PROPERTIES LABELS cli TIMEOUT 240)
