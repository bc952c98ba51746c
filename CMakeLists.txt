cmake_minimum_required(VERSION 3.22)
project(sabat VERSION 0.1.0 DESCRIPTION "Monte Carlo ensemble forecaster for zero-pressure balloon flights"
        LANGUAGES C CXX)

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(SABAT_TOP_LEVEL ON)
else()
  set(SABAT_TOP_LEVEL OFF)
endif()

option(SABAT_BUILD_TESTS "Build the sabat test suite" ${SABAT_TOP_LEVEL})
option(SABAT_BUILD_BENCHMARKS "Build the sabat benchmarks" ${SABAT_TOP_LEVEL})
option(SABAT_WERROR "Treat compiler warnings as errors" OFF)
option(SABAT_MPI "Build the MPI (hybrid MPI + OpenMP) ensemble driver" OFF)
option(SABAT_SANITIZE "Build the library, CLI and tests with AddressSanitizer + UBSan" OFF)
option(SABAT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only, docs/fuzzing.md)" OFF)
option(SABAT_PYTHON "Build the Python module sabat when pybind11 is found (src/python, docs/python.md)"
       ${SABAT_TOP_LEVEL})
# The user build (scripts/setup.sh) turns on link-time and profile-guided
# optimisation of the library and the executable; see "Link-time and
# profile-guided optimisation" below.
option(SABAT_LTO "Link-time optimisation (-flto) of the library and the sabat executable" OFF)
# The hand-written routines of include/sabat/numerics/ (cube root, atan2,
# exp near 0, Bowring's ECEF -> geodetic); OFF swaps in std::cbrt,
# std::atan2, std::exp and GeographicLib everywhere (docs/performance.md,
# "Numerics").
option(SABAT_FAST_NUMERICS "The fast numerics of include/sabat/numerics/ (OFF: libm and GeographicLib)" ON)
if(NOT SABAT_FAST_NUMERICS)  # ON is the headers' default (the same command lines as before)
  add_compile_definitions(SABAT_FAST_NUMERICS=0)
endif()
set(SABAT_PGO "" CACHE STRING
    "Profile-guided optimisation (GCC): \"\" (none), generate (instrumented build) or use (optimised with the profile)")
set_property(CACHE SABAT_PGO PROPERTY STRINGS "" generate use)
set(SABAT_PGO_DATA "" CACHE PATH "Folder of the profile (.gcda files and trained.stamp) for SABAT_PGO")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib REQUIRED)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
# Gridded weather: GRIB through ecCodes, NetCDF through netcdf-c (Debian
# libeccodes-dev, libnetcdf-dev). Found by header and library: Debian's
# eccodes.pc names an include directory that does not exist.
find_path(ECCODES_INCLUDE_DIR eccodes.h REQUIRED)
find_library(ECCODES_LIBRARY eccodes REQUIRED)
find_path(NETCDF_INCLUDE_DIR netcdf.h REQUIRED)
find_library(NETCDF_LIBRARY netcdf REQUIRED)

# Version string baked into every output file.
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE SABAT_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT SABAT_GIT_DESCRIBE)
  set(SABAT_GIT_DESCRIBE "unknown")
endif()
configure_file(include/sabat/core/version.hpp.in
               ${PROJECT_BINARY_DIR}/generated/sabat/core/version.hpp @ONLY)

# -fno-math-errno: sqrt and the other math functions need not set errno
# (nothing reads it), so GCC emits sqrtsd without the errno check and call
# for a negative argument. No value changes (IEEE results are the same).
# Not -ffast-math, which would reorder and contract floating-point
# arithmetic (results would depend on the compiler's choices).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(SABAT_MATH_FLAGS -fno-math-errno)
endif()

set(SABAT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(SABAT_WERROR)
  list(APPEND SABAT_WARNINGS -Werror)
endif()

# Sanitizers (docs/fuzzing.md): every target below is built and linked with
# them; any report aborts (-fno-sanitize-recover), so a test that triggers
# one fails.
if(SABAT_SANITIZE OR SABAT_FUZZ)
  set(SABAT_SANITIZER_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
                            -fno-sanitize-recover=all)
  add_compile_options(${SABAT_SANITIZER_FLAGS})
  add_link_options(${SABAT_SANITIZER_FLAGS})
endif()
if(SABAT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SABAT_FUZZ needs clang (CC=clang-14 CXX=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Coverage instrumentation for libFuzzer in every object, so that the same
  # objects serve the fuzz targets and, under the sanitizers, the test suite
  # (scripts/test.sh builds both in one tree); the sanitizer runtime
  # provides the instrumentation's callbacks to the tests.
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()

# The library: one static library per area, sabat_<area> (alias
# sabat::<area>), linked in the layer order of docs/architecture.md
# ("Layers"); each area adds its sources in src/<area>/CMakeLists.txt.
# The layers are enforced by the include path: the headers of an area
# (include/sabat/<area>/) are reached only through the folder
# <build>/layers/<area>, which holds one link, sabat/<area> ->
# include/sabat/<area>, and which only that area's library and, PUBLIC, the
# libraries linking it get. include/ itself is on no include path, so a
# header of a higher layer (or of a sibling not linked) is "not found": an
# upward include fails to compile. The generated core/version.hpp is core's.
set(SABAT_LAYERS "")  # the area libraries of sabat::sabat, lowest first
# What every area library gets (the external libraries its headers use).
add_library(sabat_external INTERFACE)
target_include_directories(sabat_external SYSTEM INTERFACE ${RANDOM123_INCLUDE_DIR}
                                                           ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(sabat_external INTERFACE
  Eigen3::Eigen OpenMP::OpenMP_CXX hdf5::hdf5 hdf5::hdf5_hl tomlplusplus::tomlplusplus fmt::fmt
  nlohmann_json::nlohmann_json ZLIB::ZLIB ${GeographicLib_LIBRARIES})
# sabat_layer(AREA [OUTSIDE] [LINKS area...]): the library sabat_AREA, which
# sees the headers of AREA and of the areas it links (and of what they
# link); OUTSIDE: not part of sabat::sabat (serve).
function(sabat_layer area)
  cmake_parse_arguments(PARSE_ARGV 1 arg "OUTSIDE" "" "LINKS")
  set(root ${PROJECT_BINARY_DIR}/layers/${area})
  file(MAKE_DIRECTORY ${root}/sabat)
  if(area STREQUAL "api")
    # the library API, include/sabat/sabat.hpp
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/include/sabat/sabat.hpp ${root}/sabat/sabat.hpp SYMBOLIC)
  elseif(IS_DIRECTORY ${PROJECT_SOURCE_DIR}/include/sabat/${area})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/include/sabat/${area} ${root}/sabat/${area} SYMBOLIC)
  endif()
  add_library(sabat_${area} STATIC)
  add_library(sabat::${area} ALIAS sabat_${area})
  target_include_directories(sabat_${area} PUBLIC $<BUILD_INTERFACE:${root}>)
  list(TRANSFORM arg_LINKS PREPEND sabat_)
  target_link_libraries(sabat_${area} PUBLIC ${arg_LINKS} sabat_external)
  target_compile_options(sabat_${area} PRIVATE ${SABAT_WARNINGS} ${SABAT_MATH_FLAGS})
  # Position-independent, so that the Python module (a shared object,
  # src/python) links these same libraries: one compilation of them per
  # build. -fPIC changes no arithmetic; -fno-semantic-interposition (GCC)
  # lets the compiler inline and call the library's own functions directly
  # as in -fPIE code (no call through the PLT: the speed of the executable
  # is unchanged, docs/performance.md).
  set_target_properties(sabat_${area} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(sabat_${area} PRIVATE -fno-semantic-interposition)
  endif()
  if(NOT arg_OUTSIDE)
    set(SABAT_LAYERS ${SABAT_LAYERS} sabat_${area} PARENT_SCOPE)
  endif()
endfunction()
# The layers, lowest first (docs/architecture.md): each links the layers it
# includes from; what they link comes with them.
sabat_layer(core)
target_include_directories(sabat_core PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
sabat_layer(numerics)
sabat_layer(io LINKS core)
sabat_layer(physics LINKS core numerics)
sabat_layer(atmosphere LINKS physics)
sabat_layer(geo LINKS io)
sabat_layer(flight LINKS atmosphere io)
sabat_layer(ensemble LINKS flight geo)
sabat_layer(window LINKS ensemble)
sabat_layer(outputs LINKS window)
sabat_layer(api LINKS window)
sabat_layer(fetch LINKS atmosphere io)
sabat_layer(track LINKS ensemble)
sabat_layer(forecast LINKS api fetch outputs)
# Gridded weather: ecCodes and netcdf-c are the atmosphere's own.
target_include_directories(sabat_atmosphere SYSTEM PRIVATE ${ECCODES_INCLUDE_DIR} ${NETCDF_INCLUDE_DIR})
target_link_libraries(sabat_atmosphere PRIVATE ${ECCODES_LIBRARY} ${NETCDF_LIBRARY})
foreach(area core numerics io physics atmosphere geo flight ensemble window outputs api fetch track)
  add_subdirectory(src/${area})
endforeach()
# The whole library, for the executable, the tests, the benchmarks and the
# Python module: sabat::sabat links every layer (serve is sabat::serve).
add_library(sabat INTERFACE)
add_library(sabat::sabat ALIAS sabat)
target_link_libraries(sabat INTERFACE ${SABAT_LAYERS})

# The commands (src/cli), compiled once for the thin executable sabat and,
# in an MPI build, for sabat-mpi.
add_library(sabat_commands OBJECT)
add_subdirectory(src/cli)
# `sabat serve` (its library and its command), after the commands it adds to.
add_subdirectory(src/serve)
# `sabat forecast` (its library part and its command), after the commands it adds to.
add_subdirectory(src/forecast)
target_compile_options(sabat_commands PRIVATE ${SABAT_WARNINGS} ${SABAT_MATH_FLAGS})
target_link_libraries(sabat_commands PUBLIC sabat::sabat CLI11::CLI11)
add_executable(sabat_cli)
set_target_properties(sabat_cli PROPERTIES OUTPUT_NAME sabat)
target_link_libraries(sabat_cli PRIVATE sabat_commands)

# sabat-mpi (docs/mpi.md): the same commands with the MPI backend of the
# distributed runs (src/ensemble/mpi_runner.cpp, MPI's C API only) in place
# of the library's single-process one (src/ensemble/mpi_none.cpp): its object
# comes first on the link line and defines every symbol of the other, which
# the linker then never takes from the archive. Nothing else is compiled
# again, and nothing but this executable links MPI.
if(SABAT_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI REQUIRED COMPONENTS CXX)
  add_executable(sabat_mpi src/ensemble/mpi_runner.cpp)
  set_target_properties(sabat_mpi PROPERTIES OUTPUT_NAME sabat-mpi)
  target_compile_options(sabat_mpi PRIVATE ${SABAT_WARNINGS} ${SABAT_MATH_FLAGS})
  target_link_libraries(sabat_mpi PRIVATE sabat_commands MPI::MPI_CXX)
endif()

# Link-time and profile-guided optimisation, of the library and the
# executable only (scripts/setup.sh builds the user's build/sabat so; the
# CI build and the tests leave both off: with LTO every test executable's
# link would be a whole-program optimisation). Neither changes the
# floating-point semantics (no -ffast-math, no -march), so the results are
# bitwise those of the plain Release build.
if(SABAT_LTO)
  include(CheckIPOSupported)
  check_ipo_supported(RESULT sabat_ipo_ok OUTPUT sabat_ipo_why LANGUAGES CXX)
  if(NOT sabat_ipo_ok)
    message(FATAL_ERROR "SABAT_LTO=ON: link-time optimisation is not supported here: ${sabat_ipo_why}")
  endif()
  set_target_properties(${SABAT_LAYERS} sabat_commands sabat_cli PROPERTIES INTERPROCEDURAL_OPTIMIZATION ON)
  if(SABAT_MPI)
    set_target_properties(sabat_mpi PROPERTIES INTERPROCEDURAL_OPTIMIZATION ON)
  endif()
endif()
if(NOT SABAT_PGO STREQUAL "")
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    message(FATAL_ERROR "SABAT_PGO=${SABAT_PGO}: profile-guided optimisation is written for GCC's "
                        "-fprofile-generate/-fprofile-use, not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(SABAT_PGO_DATA STREQUAL "")
    message(FATAL_ERROR "SABAT_PGO=${SABAT_PGO} needs SABAT_PGO_DATA, the folder of the profile")
  endif()
  get_filename_component(sabat_pgo_dir "${SABAT_PGO_DATA}" ABSOLUTE BASE_DIR "${CMAKE_BINARY_DIR}")
  if(SABAT_PGO STREQUAL "generate")
    set(SABAT_PGO_FLAGS
      # instrument: each object counts its branches and calls and writes
      # them at exit into a .gcda file in this folder
      -fprofile-generate=${sabat_pgo_dir}
      # the members run on OpenMP threads: atomic counter updates where the
      # target has them, so concurrent members do not lose counts
      -fprofile-update=prefer-atomic
      # name each .gcda file after the object's path relative to this build
      # folder (not its absolute path), so that the optimised build in
      # another folder finds it
      -fprofile-prefix-path=${CMAKE_BINARY_DIR})
  elseif(SABAT_PGO STREQUAL "use")
    if(NOT EXISTS "${sabat_pgo_dir}/trained.stamp")
      message(FATAL_ERROR "SABAT_PGO=use: no ${sabat_pgo_dir}/trained.stamp: train an instrumented "
                          "build (SABAT_PGO=generate) first; scripts/setup.sh does both")
    endif()
    set(SABAT_PGO_FLAGS
      # optimise with the profile: branch layout, inlining, unrolling and
      # hot/cold splitting by the measured counts
      -fprofile-use=${sabat_pgo_dir}
      # code the training did not run is optimised as without a profile,
      # not for size as if it never ran
      -fprofile-partial-training
      # the same relative .gcda names as the instrumented build
      -fprofile-prefix-path=${CMAKE_BINARY_DIR}
      # a source the training never reached has no .gcda: no warning
      -Wno-missing-profile
      # a profile older than an edited source (GCC makes the mismatch an
      # error by default): use what still matches, no error
      -Wno-coverage-mismatch)
    # A new training (scripts/setup.sh touches the stamp) recompiles every
    # source with the new profile.
    foreach(sabat_pgo_target ${SABAT_LAYERS} sabat_commands)
      get_target_property(sabat_pgo_sources ${sabat_pgo_target} SOURCES)
      set_property(SOURCE ${sabat_pgo_sources} TARGET_DIRECTORY ${sabat_pgo_target}
                   APPEND PROPERTY OBJECT_DEPENDS "${sabat_pgo_dir}/trained.stamp")
    endforeach()
  else()
    message(FATAL_ERROR "SABAT_PGO=${SABAT_PGO}: expected \"\", generate or use")
  endif()
  foreach(sabat_pgo_target ${SABAT_LAYERS} sabat_commands)
    target_compile_options(${sabat_pgo_target} PRIVATE ${SABAT_PGO_FLAGS})
  endforeach()
  # At the link too: the instrumented build links GCC's profiling runtime,
  # and with LTO the optimisation with the profile happens at the link.
  # INTERFACE: whatever links the library (the executable, tests) gets them.
  target_link_options(sabat INTERFACE ${SABAT_PGO_FLAGS})
endif()

# The Python module (src/python): skipped with a note when pybind11 is missing
# (and in the sanitizer builds, whose runtime a Python process does not load).
if(SABAT_PYTHON AND NOT SABAT_FUZZ AND NOT SABAT_SANITIZE)
  add_subdirectory(src/python)
endif()

if(SABAT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# A fuzzing build without the tests: only the libFuzzer targets.
if(SABAT_FUZZ AND NOT SABAT_BUILD_TESTS)
  add_subdirectory(tests/fuzz)
endif()

if(SABAT_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  add_subdirectory(benchmarks)
endif()
