# Benchmarks: built when Google Benchmark is found; never run as tests.
