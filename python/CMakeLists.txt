# The Python module `tsph` (docs/python.md): scenes, runs and their results as numpy arrays,
# from the same engine library the command line uses.
if(NOT TSPH_BUILD_PYTHON)
  return()
endif()
if(TSPH_BACKEND STREQUAL "Cuda")
  message(STATUS "tsph: no Python module with TSPH_BACKEND=Cuda")
  return()
endif()
# A sanitized module would need the sanitizer's runtime preloaded into python3.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  message(STATUS "tsph: no Python module in a sanitizer build")
  return()
endif()
# Debian's /usr/bin/python3 (python3-dev, python3-numpy), whose site-packages hold numpy and vtk.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3 COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "tsph: no Python module (needs Python 3 headers and pybind11: python3-dev, "
                 "pybind11-dev)")
  return()
endif()

# NO_EXTRAS: no link-time optimisation, which would only lengthen the link (the numerics are in
# the engine's libraries, compiled as for tsph-engine).
pybind11_add_module(tsph_python MODULE NO_EXTRAS tsph_module.cpp)
set_target_properties(tsph_python PROPERTIES OUTPUT_NAME tsph)
target_link_libraries(tsph_python PRIVATE tsph::engine)

set(TSPH_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
    CACHE STRING "Where `cmake --install` puts the Python module, under the prefix")
install(TARGETS tsph_python LIBRARY DESTINATION ${TSPH_PYTHON_INSTALL_DIR})

if(TSPH_BUILD_TESTS)
  # The module against the command line: the same run folders, arrays equal to their files,
  # scenes from dicts, errors (python/test_module.py).
  add_test(NAME python.module
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_module.py
                   $<TARGET_FILE:tsph_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(python.module PROPERTIES
    LABELS python TIMEOUT 120
    ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:tsph_python>;OMP_PROC_BIND=false")
endif()
