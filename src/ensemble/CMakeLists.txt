# Ensemble area: RNG streams, sampling, configuration, runner, statistics, output.
target_sources(sabat PRIVATE rng.cpp distribution.cpp parameters.cpp statistics.cpp config.cpp
                             catalog.cpp runner.cpp output.cpp)
