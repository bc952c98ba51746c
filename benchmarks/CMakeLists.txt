# Benchmarks: never run as tests. The end-to-end ensemble speed (flights/s,
# 1 -> 2 thread speed-up) is measured by scripts/bench-ensemble.sh, the
# accuracy of the default integration by bench_accuracy
# (scripts/bench-accuracy.sh); the micro-benchmarks need Google Benchmark.
add_executable(bench_accuracy bench_accuracy.cpp)
target_link_libraries(bench_accuracy PRIVATE sabat::sabat)
target_compile_options(bench_accuracy PRIVATE ${SABAT_WARNINGS})
if(benchmark_FOUND)
  add_executable(bench_ensemble bench_ensemble.cpp)
  target_link_libraries(bench_ensemble PRIVATE sabat::sabat benchmark::benchmark)
  target_compile_options(bench_ensemble PRIVATE ${SABAT_WARNINGS})
  # The numerics' kernels against the library calls (scripts/test.sh prints it).
  add_executable(bench_numerics bench_numerics.cpp)
  target_link_libraries(bench_numerics PRIVATE sabat::sabat benchmark::benchmark)
  target_compile_options(bench_numerics PRIVATE ${SABAT_WARNINGS})
endif()
# Twin experiments of the tracker (docs/tracking.md; scripts/twin-experiments.sh).
add_executable(twin_experiments twin_experiments.cpp)
target_link_libraries(twin_experiments PRIVATE sabat::sabat)
target_compile_options(twin_experiments PRIVATE ${SABAT_WARNINGS})
# The sliding window over valid times through a long forecast (docs/gridded-weather.md,
# "Memory"; scripts/bench-window.sh).
add_executable(bench_window_walk bench_window_walk.cpp)
target_link_libraries(bench_window_walk PRIVATE sabat::sabat)
target_compile_options(bench_window_walk PRIVATE ${SABAT_WARNINGS})
