# The outputs layer (include/sabat/outputs/, above window): the flight file's
# writers, the exports, the checks of a run's outputs and memory, and the
# reader of result files that `sabat serve` shows.
target_sources(sabat_outputs PRIVATE flight_output.cpp export.cpp run_checks.cpp results.cpp)
