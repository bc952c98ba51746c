#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds with warnings as
# errors (in ./build-ci), runs every test (C++ and Python) with CTest.
#   bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --werror
cd build-ci
ctest --output-on-failure -j"$(nproc)" --timeout 900
