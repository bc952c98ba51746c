#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds with warnings as
# errors (in ./build-ci), runs every test (C++ and Python) with CTest.
#   bash scripts/test.sh
# With SABAT_TEST_MPI=1, also builds the MPI variant (in ./build-mpi-ci) and
# runs its tests (ctest -L mpi, docs/mpi.md). Off by default: it is a second
# build of the library, 3.5-6 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --werror
cd build-ci
ctest --output-on-failure -j"$(nproc)" --timeout 900

if [ "${SABAT_TEST_MPI:-0}" = 1 ]; then
  cd ..
  cmake -S . -B build-mpi-ci -DCMAKE_BUILD_TYPE=Release -DSABAT_MPI=ON -DSABAT_WERROR=ON \
    >> build.log 2>&1 || { tail -40 build.log; exit 1; }
  cmake --build build-mpi-ci -j"$(nproc)" --target sabat_cli >> build.log 2>&1 ||
    { tail -60 build.log; echo "sabat test: MPI build failed (full log: build.log)"; exit 1; }
  cd build-mpi-ci
  ctest -L mpi --output-on-failure --timeout 900
fi
