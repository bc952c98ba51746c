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

# The library again, position-independent (a shared module cannot link the
# executable's -fPIE objects). Built only for the module; the same sources
# and flags, so the same results bit for bit (-fPIC changes no arithmetic;
# -fno-semantic-interposition keeps the inlining of the PIE build).
get_target_property(sabat_sources sabat SOURCES)
get_target_property(sabat_links sabat LINK_LIBRARIES)
add_library(sabat_pic STATIC EXCLUDE_FROM_ALL ${sabat_sources})
set_target_properties(sabat_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(sabat_pic PUBLIC ${PROJECT_SOURCE_DIR}/include
                                            ${PROJECT_BINARY_DIR}/generated)
target_include_directories(sabat_pic SYSTEM PUBLIC ${RANDOM123_INCLUDE_DIR}
                                                   ${GeographicLib_INCLUDE_DIRS})
target_include_directories(sabat_pic SYSTEM PRIVATE ${ECCODES_INCLUDE_DIR} ${NETCDF_INCLUDE_DIR})
target_compile_options(sabat_pic PRIVATE ${SABAT_WARNINGS} ${SABAT_MATH_FLAGS})
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(sabat_pic PRIVATE -fno-semantic-interposition)
endif()
target_link_libraries(sabat_pic PUBLIC ${sabat_links})

set(SABAT_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
# NO_EXTRAS: no link-time optimisation of the module (its link would warn, and
# the library it links is not LTO), no stripping.
pybind11_add_module(sabat_python MODULE NO_EXTRAS module.cpp)
set_target_properties(sabat_python PROPERTIES OUTPUT_NAME _sabat
                                              LIBRARY_OUTPUT_DIRECTORY ${SABAT_PYTHON_DIR}/sabat)
target_compile_options(sabat_python PRIVATE ${SABAT_WARNINGS})
target_link_libraries(sabat_python PRIVATE sabat_pic)
# The package's Python files next to the module (copied again when edited).
foreach(py __init__.py)
  configure_file(sabat/${py} ${SABAT_PYTHON_DIR}/sabat/${py} COPYONLY)
endforeach()
