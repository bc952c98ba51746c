# The Python package sabat (docs/python.md): the native module _sabat
# (pybind11, module.cpp) and the package's Python files, assembled in
# <build>/python/sabat so that PYTHONPATH=<build>/python (or the .pth file
# scripts/setup.sh writes) imports it. Skipped, with a note, when pybind11 or
# Python's headers are missing; never built in the MPI build (a Python
# process is no MPI job).
if(SABAT_MPI)
  message(STATUS "sabat: the Python module is not built with SABAT_MPI")
  return()
endif()
# The Python of the project's plots and tests (Debian's python3, with
# python3-xarray and python3-h5netcdf), not another one first on the PATH.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for the sabat module")
endif()
find_package(Python 3.9 QUIET COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND)
  message(STATUS "sabat: Python development files not found: the Python module is not built "
                 "(Debian: python3-dev)")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "sabat: pybind11 not found: the Python module is not built "
                 "(Debian: pybind11-dev python3-pybind11)")
  return()
endif()

set(SABAT_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
# NO_EXTRAS: no link-time optimisation of the module (its link would warn, and
# the library it links is not LTO), no stripping.
pybind11_add_module(sabat_python MODULE NO_EXTRAS module.cpp)
set_target_properties(sabat_python PROPERTIES OUTPUT_NAME _sabat
                                              LIBRARY_OUTPUT_DIRECTORY ${SABAT_PYTHON_DIR}/sabat)
target_compile_options(sabat_python PRIVATE ${SABAT_WARNINGS})
target_link_libraries(sabat_python PRIVATE sabat::sabat)
# The package's Python files next to the module (copied again when edited).
foreach(py __init__.py)
  configure_file(sabat/${py} ${SABAT_PYTHON_DIR}/sabat/${py} COPYONLY)
endforeach()
