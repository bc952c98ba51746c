# Ensemble area: RNG streams, sampling, configuration, runner, statistics, output.
target_sources(sabat_ensemble PRIVATE rng.cpp distribution.cpp parameters.cpp statistics.cpp config.cpp keys.cpp
                             catalog.cpp runner.cpp output.cpp run_buffer.cpp accuracy.cpp
                             checkpoint.cpp schema.cpp scratch.cpp spread_split.cpp spread_output.cpp
                             statistics_mcse.cpp targets.cpp sobol.cpp sensitivity.cpp
                             mpi_none.cpp)
# mpi_runner.cpp, the MPI backend, is compiled only for sabat-mpi (the root
# CMakeLists.txt, SABAT_MPI).
