# The audit's portable witnesses (docs/audit-witnesses.md): `mnemo audit --emit-witnesses` into the
# build tree, then every generated script with Debian's python3 (numpy + fractions), then two
# edited copies of each (run_witnesses.cmake, mutate.py), which must fail. Label `cli`; about 10 s
# for the default-depth audit, then a few seconds for the scripts.
#
# Not registered in sanitizer builds: the full audit under ASan/UBSan takes minutes, and what is
# C++ here (the generator and --emit-witnesses) runs under the sanitizers in tests_cli
# (tests/cli/audit_witness_test.cc). Not registered without /usr/bin/python3 either (then
# AuditWitness.ScriptsReproduceAndAMutatedNumberFails reports the missing interpreter, and fails
# under MNEMO_NO_SKIP=1).
if(NOT MNEMO_SANITIZE STREQUAL "OFF")
  return()
endif()
find_program(MNEMO_WITNESS_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MNEMO_WITNESS_PYTHON)
  message(STATUS "tests/witnesses: /usr/bin/python3 not found; witnesses.run_all not registered")
  return()
endif()
add_test(NAME witnesses.run_all
         COMMAND ${CMAKE_COMMAND}
                 -DMNEMO=$<TARGET_FILE:mnemo>
                 -DPYTHON=${MNEMO_WITNESS_PYTHON}
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/witnesses
                 -DMUTATE=${CMAKE_CURRENT_SOURCE_DIR}/mutate.py
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_witnesses.cmake)
set_tests_properties(witnesses.run_all PROPERTIES LABELS cli TIMEOUT 300)
