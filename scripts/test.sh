#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds with warnings as
# errors (in ./build-ci), runs every test (C++ and Python) with CTest.
#   bash scripts/test.sh
# It also builds the MPI variant (in ./build-mpi-ci) and runs its tests
# (ctest -L mpi, docs/mpi.md): about 2.5 minutes more on 2 idle cores;
# SABAT_TEST_MPI=0 skips it.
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

cd build-ci
ctest --output-on-failure -j"$(nproc)" --timeout 900
