# Tests of the MPI build (-DSABAT_MPI=ON), label "mpi": `ctest -L mpi`.
# `sabat-mpi ensemble` and `sabat-mpi window` under `mpirun -np 1/2/3` against
# the single-process run (this build's sabat, or SABAT_MPI_REFERENCE_BINARY):
# every dataset and attribute bitwise equal (compare_h5.py), the same summary
# statistics or CSV table; a bad file gives exit 2 with one error line; a failing rank gives
# exit 1 and no output file.
# MPIEXEC_EXECUTABLE comes from find_package(MPI); the flags suit OpenMPI
# as root on a machine with fewer cores than ranks.
set(SABAT_MPIEXEC_FLAGS "--allow-run-as-root;--oversubscribe"
    CACHE STRING "flags for MPIEXEC_EXECUTABLE in the MPI tests")
set(SABAT_MPI_REFERENCE_BINARY "" CACHE FILEPATH
    "single-process sabat to compare with (default: this build's sabat)")
find_program(SABAT_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

set(check ${SABAT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi.py)
set(common --sabat $<TARGET_FILE:sabat_mpi> --mpiexec ${MPIEXEC_EXECUTABLE})
foreach(flag IN LISTS SABAT_MPIEXEC_FLAGS)
  list(APPEND common --mpiexec-flag=${flag})
endforeach()
if(SABAT_MPI_REFERENCE_BINARY)
  list(APPEND common --reference ${SABAT_MPI_REFERENCE_BINARY})
else()
  list(APPEND common --reference $<TARGET_FILE:sabat_cli>)
endif()

set(december ${PROJECT_SOURCE_DIR}/ensembles/ny-alesund-december.toml)
set(tracks ${CMAKE_CURRENT_SOURCE_DIR}/december-tracks.toml)
add_test(NAME mpi.december_np1 COMMAND ${check} same ${common} --np 1 -- ${december} --members 40)
add_test(NAME mpi.december_np2 COMMAND ${check} same ${common} --np 2 -- ${december} --members 40)
add_test(NAME mpi.december_np2_threads2
         COMMAND ${check} same ${common} --np 2 -- ${december} --members 40 --threads 2)
add_test(NAME mpi.tracks_np2 COMMAND ${check} same ${common} --np 2 -- ${tracks})
add_test(NAME mpi.tracks_np3 COMMAND ${check} same ${common} --np 3 -- ${tracks})
# Blocks gathered in many rounds of 4 000 bytes (the default is 64 MiB).
add_test(NAME mpi.tracks_np3_small_rounds
         COMMAND ${check} same ${common} --np 3 --mpi-arg=--test-round-bytes --mpi-arg=4000 --
                 ${tracks})
# Every rank's series in its scratch file (the default spills above 8 MiB):
# rank 0 unpacks the others' blocks into its own.
add_test(NAME mpi.tracks_np3_spilled
         COMMAND ${check} same ${common} --np 3 --mpi-arg=--test-spill-above --mpi-arg=0 --
                 ${tracks})
add_test(NAME mpi.replay_member_np2
         COMMAND ${check} same ${common} --np 2 -- ${tracks} --member 11)
add_test(NAME mpi.window_np2
         COMMAND ${check} same-window ${common} --np 2 --
                 ${CMAKE_CURRENT_SOURCE_DIR}/window-february.toml --members 2)
# Gridded weather: an ensemble over the physics through the GFS forecast, and
# a window whose candidates are the forecast's valid times.
add_test(NAME mpi.gfs_ensemble_np2
         COMMAND ${check} same ${common} --np 2 --
                 ${PROJECT_SOURCE_DIR}/ensembles/gfs-2011-01-15-ensemble.toml --members 6)
add_test(NAME mpi.gfs_window_np2
         COMMAND ${check} same-window ${common} --np 2 -- ${CMAKE_CURRENT_SOURCE_DIR}/window-gfs.toml)
# Each candidate's series in a scratch file on every rank.
add_test(NAME mpi.gfs_window_np2_spilled
         COMMAND ${check} same-window ${common} --np 2 --mpi-arg=--test-spill-above --mpi-arg=0 --
                 ${CMAKE_CURRENT_SOURCE_DIR}/window-gfs.toml)
add_test(NAME mpi.bad_file_np2 COMMAND ${check} bad-file ${common} --np 2)
add_test(NAME mpi.rank_failure_np2 COMMAND ${check} rank-failure ${common} --np 2)
set_tests_properties(
  mpi.december_np1 mpi.december_np2 mpi.december_np2_threads2 mpi.tracks_np2 mpi.tracks_np3
  mpi.tracks_np3_small_rounds mpi.tracks_np3_spilled mpi.replay_member_np2 mpi.window_np2
  mpi.gfs_ensemble_np2 mpi.gfs_window_np2 mpi.gfs_window_np2_spilled mpi.bad_file_np2
  mpi.rank_failure_np2
  PROPERTIES LABELS mpi TIMEOUT 300 PROCESSORS 2)
