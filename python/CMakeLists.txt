# The `mnemo` Python module (pybind11): the oracle's ops on numpy arrays, same names, fields,
# numbers and error messages as `mnemo oracle` (python/mnemo_module.cc, docs/python.md).
#
# Built when Python 3 (interpreter, development files, NumPy) and pybind11 are found; skipped with
# a message otherwise. Not built in sanitizer builds (MNEMO_SANITIZE): an ASan/TSan extension
# cannot be loaded by the uninstrumented python3 (the runtime must come first in the process), so
# the asan/tsan presets neither build nor test it.
#
# The interpreter is Debian's /usr/bin/python3 unless -DPython3_EXECUTABLE=... says otherwise: a
# python3 earlier on PATH (pyenv, a venv) usually lacks NumPy, and the module must match the
# interpreter that imports it (its ABI tag, .cpython-311-x86_64-linux-gnu.so).
set(MNEMO_PYTHON_MODULE_DIR "" PARENT_SCOPE)
if(NOT MNEMO_SANITIZE STREQUAL "OFF")
  message(STATUS "mnemo Python module: not built in a sanitizer build (MNEMO_SANITIZE=${MNEMO_SANITIZE})")
  return()
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module NumPy)
if(NOT Python3_FOUND)
  message(STATUS "mnemo Python module: not built (Python 3 with development files and NumPy not found)")
  return()
endif()
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "mnemo Python module: not built (pybind11 not found; Debian: pybind11-dev)")
  return()
endif()
message(STATUS "mnemo Python module: built for ${Python3_EXECUTABLE} (${Python3_VERSION}, pybind11 ${pybind11_VERSION})")

# NO_EXTRAS: no LTO and no strip (the libraries it links are not LTO objects; the module's own code
# is glue). The target is mnemo_python, the file mnemo.<abi>.so (the executable is also `mnemo`).
pybind11_add_module(mnemo_python MODULE NO_EXTRAS mnemo_module.cc)
set_target_properties(mnemo_python PROPERTIES OUTPUT_NAME mnemo
                                              LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# mnemo_oracle, mnemo::reference and mnemo::core are built with POSITION_INDEPENDENT_CODE (see
# their CMakeLists.txt), which a shared object needs.
target_link_libraries(mnemo_python PRIVATE mnemo_oracle mnemo::reference mnemo::core)
# The static libraries' symbols stay inside the module (no clash with another extension).
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_link_options(mnemo_python PRIVATE "LINKER:--exclude-libs,ALL")
endif()

# Where the tests import it from, and where `cmake --install` puts it: a dist-packages directory
# of the prefix, <prefix>/lib/python3/dist-packages (Debian's layout: on sys.path for
# --prefix /usr; for another prefix add it to PYTHONPATH, or pass -DMNEMO_PYTHON_INSTALL_DIR=...).
set(MNEMO_PYTHON_MODULE_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
set(MNEMO_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
set(MNEMO_PYTHON_INSTALL_DIR "lib/python3/dist-packages"
    CACHE STRING "Where `cmake --install` puts the mnemo Python module (relative to the prefix)")
install(TARGETS mnemo_python LIBRARY DESTINATION ${MNEMO_PYTHON_INSTALL_DIR} COMPONENT python)
