#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds with warnings as
# errors (in ./build-ci), runs every test (C++ and Python) with CTest.
#   bash scripts/test.sh
# Then builds the MPI variant (in ./build-mpi-ci) and runs its tests
# (ctest -L mpi, docs/mpi.md): about 2.5 minutes more on 2 idle cores;
# SABAT_TEST_MPI=0 skips it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --werror
cd build-ci
ctest --output-on-failure -j"$(nproc)" --timeout 900

if [ "${SABAT_TEST_MPI:-1}" != 0 ]; then
  cd ..
  cmake -S . -B build-mpi-ci -DCMAKE_BUILD_TYPE=Release -DSABAT_MPI=ON -DSABAT_WERROR=ON \
    >> build.log 2>&1 || { tail -40 build.log; exit 1; }
  cmake --build build-mpi-ci -j"$(nproc)" --target sabat_cli >> build.log 2>&1 ||
    { tail -60 build.log; echo "sabat test: MPI build failed (full log: build.log)"; exit 1; }
  cd build-mpi-ci
  ctest -L mpi --output-on-failure -j"$(nproc)" --timeout 900
fi
