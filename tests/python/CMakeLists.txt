# The Python module's unittest suite (test_mnemo.py), run by Debian's interpreter against the
# module and the `mnemo` binary of this build: label `cli`, a few seconds. The golden set
# (tests/data/oracle_golden/) is required: its absence fails the test (MNEMO_REQUIRE_GOLDEN).
# Registered only when the module is built (python/CMakeLists.txt: not in sanitizer builds, not
# without Python/pybind11).
if(NOT TARGET mnemo_python)
  return()
endif()
add_test(NAME python.test_mnemo
         COMMAND ${MNEMO_PYTHON_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/test_mnemo.py -v)
set_tests_properties(python.test_mnemo PROPERTIES
  LABELS cli
  TIMEOUT 120
  ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:mnemo_python>;MNEMO_BINARY=$<TARGET_FILE:mnemo>;MNEMO_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONNOUSERSITE=1;MNEMO_REQUIRE_GOLDEN=1")
