#!/usr/bin/env bash
# Installs what sabat needs (Debian packages) when it is missing, then
# configures and builds sabat (Release) in ./build, or with --werror
# (warnings are errors, as in CI) in ./build-ci.
#   bash scripts/setup.sh [--werror]
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  g++ cmake make pkg-config git
  libeigen3-dev libhdf5-dev libtomlplusplus-dev libcli11-dev libfmt-dev
  libgeographiclib-dev librandom123-dev nlohmann-json3-dev zlib1g-dev
  libgtest-dev libbenchmark-dev
  libeccodes-dev libeccodes-tools libnetcdf-dev netcdf-bin
  python3 python3-h5py python3-numpy python3-matplotlib python3-xarray python3-h5netcdf
  gmt-gshhg-low
)
# CI (--werror, scripts/test.sh) also tests the MPI build unless
# SABAT_TEST_MPI=0 (docs/mpi.md).
if [ "${1:-}" = "--werror" ] && [ "${SABAT_TEST_MPI:-1}" != 0 ]; then
  PACKAGES+=(libopenmpi-dev openmpi-bin)
fi
# ... and runs the libFuzzer targets (docs/fuzzing.md) unless SABAT_TEST_FUZZ=0:
# clang with its sanitizer and libFuzzer runtimes and its OpenMP.
if [ "${1:-}" = "--werror" ] && [ "${SABAT_TEST_FUZZ:-1}" != 0 ]; then
  PACKAGES+=(clang-14 libclang-rt-14-dev libomp-14-dev)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "sabat setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

WERROR=OFF
DIR=build
if [ "${1:-}" = "--werror" ]; then WERROR=ON; DIR=build-ci; fi
LOG="$DIR.log"
cmake -S . -B "$DIR" -DCMAKE_BUILD_TYPE=Release -DSABAT_WERROR="$WERROR" > "$LOG" 2>&1 || { cat "$LOG"; exit 1; }
# The user build needs only the executable; the CI build builds everything (tests, benchmarks).
TARGET=()
if [ "$WERROR" = OFF ]; then TARGET=(--target sabat_cli); fi
cmake --build "$DIR" -j"$(nproc)" "${TARGET[@]}" >> "$LOG" 2>&1 || { tail -60 "$LOG"; echo "sabat setup: build failed (full log: $LOG)"; exit 1; }
echo "sabat setup: built $DIR/sabat"
