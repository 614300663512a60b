# The Python module `abical` (pybind11): python/abical/__init__.py over the
# compiled abical._abical. Built into ${PROJECT_BINARY_DIR}/python/abical, so
# that PYTHONPATH=build/python imports it from the build tree; installed to
# ABICAL_PYTHON_INSTALL_DIR (Debian's dist-packages by default).
# Debian's python3 (where python3-numpy and python3-dev are), not one earlier
# on PATH (pyenv), unless the caller names one.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
set(ABICAL_PYTHON_DEFAULT OFF)
# Not under the sanitizers: an ASan-built module cannot load into a plain python3.
if(pybind11_FOUND AND Python3_FOUND AND NOT ABICAL_SANITIZE)
  set(ABICAL_PYTHON_DEFAULT ON)
endif()
option(ABICAL_PYTHON "Build the Python module (needs pybind11-dev, python3-dev)"
  ${ABICAL_PYTHON_DEFAULT})
if(NOT ABICAL_PYTHON)
  message(STATUS "Python module: off (pybind11 or the Python headers not found)")
  return()
endif()
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "ABICAL_PYTHON=ON needs pybind11 (Debian: pybind11-dev)")
endif()
set(ABICAL_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
  "where `cmake --install` puts the abical Python package, relative to the prefix")

set(pkg ${PROJECT_BINARY_DIR}/python/abical)
pybind11_add_module(abical_python MODULE abical_module.cc)
target_link_libraries(abical_python PRIVATE abical::abical)
set_target_properties(abical_python PROPERTIES OUTPUT_NAME _abical LIBRARY_OUTPUT_DIRECTORY ${pkg})
add_custom_command(OUTPUT ${pkg}/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/abical/__init__.py ${pkg}/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/abical/__init__.py)
add_custom_target(abical_python_files ALL DEPENDS ${pkg}/__init__.py)
add_dependencies(abical_python abical_python_files)
if(BUILD_SHARED_LIBS)  # the installed module finds the installed libabical.so
  file(RELATIVE_PATH to_lib /p/${ABICAL_PYTHON_INSTALL_DIR}/abical /p/${CMAKE_INSTALL_LIBDIR})
  set_target_properties(abical_python PROPERTIES INSTALL_RPATH "$ORIGIN/${to_lib}")
endif()
install(TARGETS abical_python LIBRARY DESTINATION ${ABICAL_PYTHON_INSTALL_DIR}/abical)
install(FILES abical/__init__.py DESTINATION ${ABICAL_PYTHON_INSTALL_DIR}/abical)
set(ABICAL_PYTHON_PATH ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
