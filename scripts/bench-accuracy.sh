#!/usr/bin/env bash
# Accuracy of the default integration: the December study flown with the
# default settings and with the reference integration (rtol 1e-10, max step
# 5 s, include/sabat/flight/reference.hpp), and per member the largest
# deviation of float altitude [m], time to full inflation [s], final
# position [km] and maximum ascent speed [m/s], beside the ensemble's spread.
#   scripts/bench-accuracy.sh [BUILD_DIR] [MEMBERS] [THREADS] [ENSEMBLE_FILE]
# Defaults: build, 1000 members, all cores, the December study. The same
# ensemble at the reference tolerance takes ~8x the default's time. The
# bounds held by the test suite: tests/ensemble/test_accuracy.cpp.
# The same reference run from the command line: `sabat ensemble FILE --reference`.
# The accuracy of the numerics (include/sabat/numerics/, each routine
# against libm's long double or GeographicLib over its domain, docs/performance.md
# "Numerics"): the contract test with more samples,
#   scripts/bench-accuracy.sh --numerics [BUILD_DIR] [SAMPLES]   (default 2e7)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
if [ "${1:-}" = --numerics ]; then
  build="${2:-$here/build}"
  [ -f "$build/CMakeCache.txt" ] || { echo "bench-accuracy.sh: $build is not a build folder (bash scripts/setup.sh)"; exit 2; }
  cmake --build "$build" -j2 --target test_numerics > /dev/null
  SABAT_NUMERICS_SAMPLES="${3:-20000000}" "$build/tests/numerics/test_numerics" --gtest_filter='NumericsContract.*'
  exit
fi
build="${1:-$here/build}"
members="${2:-1000}"
threads="${3:-0}"
file="${4:-$here/ensembles/ny-alesund-december.toml}"
[ -f "$build/CMakeCache.txt" ] || { echo "bench-accuracy.sh: $build is not a build folder (bash scripts/setup.sh)"; exit 2; }
cmake --build "$build" -j2 --target bench_accuracy > /dev/null
"$build/benchmarks/bench_accuracy" "$file" "$members" "$threads"
