# Benchmarks: built when Google Benchmark is found; never run as tests.
# The end-to-end ensemble speed (flights/s, 1 -> 2 thread speed-up) is
# measured by scripts/bench-ensemble.sh.
if(benchmark_FOUND)
  add_executable(bench_ensemble bench_ensemble.cpp)
  target_link_libraries(bench_ensemble PRIVATE sabat::sabat benchmark::benchmark)
  target_compile_options(bench_ensemble PRIVATE ${SABAT_WARNINGS})
endif()
