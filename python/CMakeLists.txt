# The Python module `popengine` (pybind11; NumPy arrays out): the library's own API (engine.cpp, problems.cpp,
# config_keywords.cpp) and, in module.cpp, the CLI's commands over its own code (popengine_cli: its flag tables
# and checks, the reference loading, the main job), so those accept, refuse and run exactly what the command
# line does. Built where pybind11 and Python 3's headers are found
# (scripts/install-deps.sh installs Debian's), skipped with a message elsewhere.

# Debian's pybind11, NumPy and pytest are built for Debian's interpreter; a python3 earlier on PATH (pyenv, a
# virtual environment) may lack them. -DPython3_EXECUTABLE=... chooses another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "popengine: Python module off (needs pybind11 and Python 3's headers: scripts/install-deps.sh installs them)")
  return()
endif()
message(STATUS "popengine: Python module on (${Python3_EXECUTABLE}, pybind11 ${pybind11_VERSION})")

# An extension module is a shared object, so the libraries it links must be position-independent (the problems'
# lane objects are already: cmake/popengine_problem.cmake).
set_target_properties(popengine_lib popengine_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(TARGET popengine_mpi)
  set_target_properties(popengine_mpi PROPERTIES POSITION_INDEPENDENT_CODE ON)   # popengine_cli links it
endif()

# NO_EXTRAS: no link-time optimisation, which would recompile the kernels' callers with other flags.
pybind11_add_module(popengine_python NO_EXTRAS module.cpp results.cpp problems.cpp config_keywords.cpp engine.cpp)
set_target_properties(popengine_python PROPERTIES OUTPUT_NAME popengine)
target_link_libraries(popengine_python PRIVATE popengine_cli)

# Debian's layout, version-independent; the README's PYTHONPATH line names it.
set(POPENGINE_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING "where cmake --install puts the Python module, under the prefix")
install(TARGETS popengine_python LIBRARY DESTINATION ${POPENGINE_PYTHON_INSTALL_DIR} COMPONENT python)
# The type stubs beside the module, in the build's folder as in the prefix, where type checkers look for them.
add_custom_command(TARGET popengine_python POST_BUILD
                   COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/popengine.pyi $<TARGET_FILE_DIR:popengine_python>)
install(FILES popengine.pyi DESTINATION ${POPENGINE_PYTHON_INSTALL_DIR} COMPONENT python)

# One ctest entry per tests/python/test_*.py, run by Debian's pytest with the module built here first on the path
# and validation on, as the C++ suites. Any non-zero pytest status fails, 5 (no test collected) included.
if(POPENGINE_BUILD_TESTS)
  set(test_environment PYTHONPATH=$<TARGET_FILE_DIR:popengine_python> PYTHONDONTWRITEBYTECODE=1 POPENGINE_VALIDATION=1
      LP_NUM_THREADS=0 POPENGINE_CLI=$<TARGET_FILE:popengine> POPENGINE_BUILD_DIR=${CMAKE_BINARY_DIR}
      POPENGINE_CMAKE=${CMAKE_COMMAND})
  if(POPENGINE_SANITIZE)
    # An instrumented module in an uninstrumented python3: the ASan runtime must be loaded first, and with it
    # libstdc++, whose __cxa_throw ASan intercepts when it starts.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE asan OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so OUTPUT_VARIABLE stdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND test_environment "LD_PRELOAD=${asan} ${stdcxx}")
  endif()
  file(GLOB popengine_python_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
  foreach(test_file ${popengine_python_tests})
    get_filename_component(test_name ${test_file} NAME_WE)
    string(REGEX REPLACE "^test_" "" test_name ${test_name})
    add_test(NAME Python.${test_name} COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file})
    set_tests_properties(Python.${test_name} PROPERTIES TIMEOUT 600 ENVIRONMENT "${test_environment}")
    if(test_name STREQUAL "install")
      set_tests_properties(Python.${test_name} PROPERTIES RESOURCE_LOCK build_install)   # as Install.*
    endif()
  endforeach()
endif()
