# Fuzzing (docs/fuzzing.md). The harnesses (harness.cpp) are shared by the
# libFuzzer targets, built with -DSABAT_FUZZ=ON and clang, and by the CTest
# replay of the seed corpus and of past crashes, built in every test build
# (a fuzzing build with the tests has both).
add_library(sabat_fuzz_harness STATIC harness.cpp)
target_link_libraries(sabat_fuzz_harness PUBLIC sabat::sabat)
target_compile_options(sabat_fuzz_harness PRIVATE ${SABAT_WARNINGS})

if(SABAT_FUZZ)
  set(SABAT_FUZZ_TARGETS wyoming_list wyoming_csv wyoming_derived_csv igra2 sounding_any gzip
                         toml_flight toml_ensemble toml_window toml_campaign geojson gshhg grib netcdf
                         checkpoint telemetry fetch_index)
  foreach(t IN LISTS SABAT_FUZZ_TARGETS)
    add_executable(fuzz_${t} fuzz_target.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE SABAT_FUZZ_TARGET="${t}")
    target_compile_options(fuzz_${t} PRIVATE ${SABAT_WARNINGS})
    target_link_libraries(fuzz_${t} PRIVATE sabat_fuzz_harness)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endforeach()
  add_custom_target(fuzz_all)
  foreach(t IN LISTS SABAT_FUZZ_TARGETS)
    add_dependencies(fuzz_all fuzz_${t})
  endforeach()
endif()
if(SABAT_BUILD_TESTS)
  sabat_add_test(test_fuzz_corpus test_corpus.cpp)
  target_link_libraries(test_fuzz_corpus PRIVATE sabat_fuzz_harness)
endif()
