sabat_add_test(test_cli test_cli.cpp)

# Public headers pull in neither toml++ nor hdf5.h (check_public_headers.py).
add_test(NAME PublicHeaders.NoTomlNoHdf5
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_public_headers.py
                 ${CMAKE_CXX_COMPILER} ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)

# scripts/sabatplot is an installable package and sabat-plot runs it (check_python_package.py).
add_test(NAME PythonPackage.BuildsInstallsAndRuns
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_python_package.py
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(PythonPackage.BuildsInstallsAndRuns PROPERTIES TIMEOUT 120)

# The layers of docs/architecture.md are the build's: each area library's
# include path finds the headers of the areas it links and no others
# (check_layers.py, over compile_commands.json).
add_test(NAME Layers.TheBuildEnforcesTheTable
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py
                 ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(Layers.TheBuildEnforcesTheTable PROPERTIES TIMEOUT 300)

# No function over 80 lines without a reason beside it (docs/architecture.md,
# "Function length"): scripts/long-functions.py --check over src/ and include/,
# and the scanner itself on cases with known answers.
add_test(NAME LongFunctions.EachHasItsReason
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/long-functions.py --check
                 ${PROJECT_SOURCE_DIR})
add_test(NAME LongFunctions.ScannerFindsTheFunctions
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_long_functions.py
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(LongFunctions.EachHasItsReason LongFunctions.ScannerFindsTheFunctions
                     PROPERTIES LABELS script TIMEOUT 60)

# Every C++ source is formatted by the project's .clang-format (check_format.py;
# scripts/setup.sh installs clang-format-14 for the suite).
find_program(SABAT_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(SABAT_CLANG_FORMAT)
  add_test(NAME Format.TheSourcesAreClangFormatted
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_format.py
                   ${SABAT_CLANG_FORMAT} ${PROJECT_SOURCE_DIR})
  set_tests_properties(Format.TheSourcesAreClangFormatted PROPERTIES LABELS script TIMEOUT 120)
endif()
