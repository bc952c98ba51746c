# sabat_add_test(NAME SOURCES...): one GoogleTest executable per area, each
# test case registered with CTest. Tests find shipped data through
# SABAT_SOURCE_DIR (a compile definition of the tests only, so that the
# library's objects do not depend on where the source tree is).
function(sabat_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE sabat::sabat GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${SABAT_WARNINGS})
  target_compile_definitions(${name} PRIVATE SABAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SABAT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../data"
                                             SABAT_BINARY="$<TARGET_FILE:sabat_cli>")
  add_dependencies(${name} sabat_cli)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

include(GoogleTest)
foreach(area core atmosphere numerics physics flight ensemble io cli plots window python fetch track forecast)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
# `sabat serve` (docs/serve.md).
add_subdirectory(serve)
# The fuzz corpus replay (and, in a fuzzing build, the libFuzzer targets).
add_subdirectory(fuzz)

# The MPI build's tests (mpirun against the single-process run): tests/mpi.
if(SABAT_MPI)
  add_subdirectory(mpi)
endif()
