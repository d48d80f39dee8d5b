# The heft Python module (pybind11 + numpy, from Debian's packages): the package `heft` is built into
# ${CMAKE_CURRENT_BINARY_DIR} (heft/__init__.py + heft/_heft.*.so); put that directory on PYTHONPATH.
#
# Debian's interpreter is preferred: a `python3` earlier on PATH (pyenv, a venv) may lack numpy.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the heft module and its tests")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(STATUS "heft Python module: skipped (no Python 3 interpreter with development files)")
  return()
endif()
# pybind11 2.10 picks its interpreter through FindPythonInterp unless told to use FindPython.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "heft Python module: skipped (pybind11 not found; Debian: apt-get install pybind11-dev)")
  return()
endif()
message(STATUS "heft Python module: pybind11 ${pybind11_VERSION}, ${Python3_EXECUTABLE}")

# Several translation units so that a 2-core build compiles them in parallel.
pybind11_add_module(heft_python MODULE
  src/bind_core.cpp
  src/bind_estimators.cpp
  src/bind_live.cpp
  src/bind_options.cpp
  src/bind_robot_sim.cpp)
set_target_properties(heft_python PROPERTIES
  OUTPUT_NAME _heft
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/heft)
target_link_libraries(heft_python PRIVATE heft::heft)
target_compile_options(heft_python PRIVATE -Wall -Wextra -Wpedantic)

# The pure-Python part of the package, next to the extension.
configure_file(heft/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/heft/__init__.py COPYONLY)

# `cmake --install`: the package `heft` (extension + __init__.py) into HEFT_PYTHON_INSTALL_DIR, relative
# to the install prefix. The default is the interpreter's posix_prefix layout (lib/python3.X/site-packages):
# on sys.path for `--prefix ~/.local` (the user site) and for a virtual environment's prefix; for another
# prefix, set PYTHONPATH or give -DHEFT_PYTHON_INSTALL_DIR (Debian's system layout: lib/python3/dist-packages).
execute_process(COMMAND ${Python3_EXECUTABLE} -c
  "import sysconfig; print(sysconfig.get_path('platlib', 'posix_prefix', {'platbase': '', 'base': ''}).lstrip('/'))"
  OUTPUT_VARIABLE heft_python_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
set(HEFT_PYTHON_INSTALL_DIR "${heft_python_platlib}" CACHE STRING
  "Where cmake --install puts the Python package heft, relative to CMAKE_INSTALL_PREFIX")
install(TARGETS heft_python LIBRARY DESTINATION ${HEFT_PYTHON_INSTALL_DIR}/heft COMPONENT python)
install(FILES heft/__init__.py DESTINATION ${HEFT_PYTHON_INSTALL_DIR}/heft COMPONENT python)

# The tests need numpy and pytest in that interpreter (Debian: python3-numpy, python3-pytest).
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, pytest"
  RESULT_VARIABLE heft_python_test_deps OUTPUT_QUIET ERROR_QUIET)
if(HEFT_BUILD_TESTS AND NOT heft_python_test_deps EQUAL 0)
  message(STATUS "heft Python tests: skipped (${Python3_EXECUTABLE} lacks numpy or pytest)")
elseif(HEFT_BUILD_TESTS)
  add_test(NAME heft_python_pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/tests
            -p no:cacheprovider --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-tmp
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set(heft_python_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "HEFT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(TARGET heft_cli)
    list(APPEND heft_python_env "HEFT_CLI=$<TARGET_FILE:heft_cli>")
  endif()
  set_tests_properties(heft_python_pytest PROPERTIES ENVIRONMENT "${heft_python_env}" TIMEOUT 900)
  # `pip install --no-build-isolation .` offline into a virtual environment, reusing this build tree,
  # and `cmake --install --component python` (tests/package/pip_install_test.sh).
  add_test(NAME heft_pip_install
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/package/pip_install_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(heft_pip_install PROPERTIES TIMEOUT 600 LABELS package SKIP_RETURN_CODE 77)
endif()
