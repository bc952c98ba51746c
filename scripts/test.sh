#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds with warnings as
# errors (in ./build-ci), runs every test (C++ and Python) with CTest.
#   bash scripts/test.sh
# It also builds the MPI variant (in ./build-mpi-ci) and runs its tests
# (ctest -L mpi, docs/mpi.md): about 2.5 minutes more on 2 idle cores;
# SABAT_TEST_MPI=0 skips it.
# Then a short run of every fuzz target (./build-fuzz-ci, clang-14,
# docs/fuzzing.md; SABAT_TEST_FUZZ=0 skips it, SABAT_FUZZ_SECONDS sets the
# time per target, 10 s by default).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --werror

# The MPI variant first (./build-mpi-ci), so that the main suite's summary
# is the last thing printed.
if [ "${SABAT_TEST_MPI:-1}" != 0 ]; then
  cmake -S . -B build-mpi-ci -DCMAKE_BUILD_TYPE=Release -DSABAT_MPI=ON -DSABAT_WERROR=ON \
    > build-mpi-ci.log 2>&1 || { tail -40 build-mpi-ci.log; exit 1; }
  cmake --build build-mpi-ci -j"$(nproc)" --target sabat_cli >> build-mpi-ci.log 2>&1 ||
    { tail -60 build-mpi-ci.log; echo "sabat test: MPI build failed (full log: build-mpi-ci.log)"; exit 1; }
  (cd build-mpi-ci && ctest -L mpi --output-on-failure -j"$(nproc)" --timeout 900)
fi

# ---------------------------------------------------------------------------
# Fuzzing: every libFuzzer target of tests/fuzz for a short fixed time from
# its seed corpus (docs/fuzzing.md has the long-campaign command). Warnings
# are not errors here: clang warns about things gcc (the -Werror build) does not.
if [ "${SABAT_TEST_FUZZ:-1}" != 0 ]; then
  CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz-ci -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSABAT_FUZZ=ON -DSABAT_BUILD_TESTS=OFF -DSABAT_BUILD_BENCHMARKS=OFF \
    > build-fuzz-ci.log 2>&1 || { tail -40 build-fuzz-ci.log; exit 1; }
  cmake --build build-fuzz-ci -j"$(nproc)" --target fuzz_all >> build-fuzz-ci.log 2>&1 ||
    { tail -60 build-fuzz-ci.log; echo "sabat test: fuzz build failed (full log: build-fuzz-ci.log)"; exit 1; }
  rm -rf build-fuzz-ci/fuzz-work
  bash scripts/fuzz.sh build-fuzz-ci --seconds "${SABAT_FUZZ_SECONDS:-10}"
fi

cd build-ci
ctest --output-on-failure -j"$(nproc)" --timeout 900
