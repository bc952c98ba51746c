#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds with warnings as
# errors (in ./build-ci, with sabat-mpi), runs every test (C++, Python, MPI)
# with CTest, and before that the suite once more under the sanitizers and
# short fuzz runs (one clang build, ./build-asan). Each stage prints the
# time it took.
#   bash scripts/test.sh
# Optional parts:
#   SABAT_TEST_MPI=0       builds no sabat-mpi and so skips its tests (ctest -L
#                          mpi, docs/mpi.md; about 45 s of tests)
#   SABAT_TEST_FUZZ=0      skips the short fuzz runs: each libFuzzer target for
#                          SABAT_FUZZ_RUNS (50 000) executions from seed
#                          SABAT_FUZZ_SEED (1), repeatable (docs/fuzzing.md),
#                          2-30 s each; a crash or a broken property fails
#   SABAT_TEST_SANITIZE=0  skips the suite under AddressSanitizer +
#                          UndefinedBehaviorSanitizer (all but the tests
#                          labelled `script`; docs/fuzzing.md; any report
#                          fails); with both skipped, no build-asan
set -euo pipefail
cd "$(dirname "$0")/.."
start_all=$(date +%s)
bash scripts/setup.sh --werror
echo "sabat test: set-up and build-ci took $(( $(date +%s) - start_all )) s"

# The stages' builds through ccache when it is there (scripts/setup.sh
# installs it), with paths relative to the checkout.
LAUNCHER=()
if command -v ccache > /dev/null 2>&1; then
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
  LAUNCHER=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi

stage_start=0
stage() { stage_start=$(date +%s); echo "sabat test: $1"; }
stage_done() { echo "sabat test: $1 took $(( $(date +%s) - stage_start )) s"; }

# One clang build (./build-asan) for the sanitizer and the fuzzing stages:
# every object with AddressSanitizer + UndefinedBehaviorSanitizer and
# libFuzzer's coverage instrumentation (-DSABAT_SANITIZE=ON -DSABAT_FUZZ=ON),
# so that the library is compiled once for the whole suite under the
# sanitizers and for the fuzz targets. Debug information: line tables only
# (what a report's stack trace needs). It is also the build with
# -DSABAT_FAST_NUMERICS=OFF: its physics calls libm and GeographicLib where
# build-ci calls the hand-written routines of include/sabat/numerics/, so
# the suite (the routines' accuracy contracts, the integration's accuracy
# against the reference, the regression cases) runs both ways
# (docs/performance.md, "Numerics").
SANITIZE="${SABAT_TEST_SANITIZE:-1}"
FUZZ="${SABAT_TEST_FUZZ:-1}"
if [ "$SANITIZE" != 0 ] || [ "$FUZZ" != 0 ]; then
  stage "sanitizer build (build-asan: clang-14, ASan + UBSan + libFuzzer coverage)"
  TESTS=ON
  if [ "$SANITIZE" = 0 ]; then TESTS=OFF; fi
  CC=clang-14 CXX=clang++-14 cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
    -DSABAT_SANITIZE=ON -DSABAT_FUZZ=ON -DSABAT_FAST_NUMERICS=OFF \
    -DSABAT_BUILD_TESTS="$TESTS" -DSABAT_BUILD_BENCHMARKS=OFF \
    "${LAUNCHER[@]}" > build-asan.log 2>&1 || { tail -40 build-asan.log; exit 1; }
  cmake --build build-asan -j"$(nproc)" >> build-asan.log 2>&1 ||
    { tail -60 build-asan.log; echo "sabat test: sanitizer build failed (full log: build-asan.log)"; exit 1; }
  stage_done "sanitizer build"
fi

# The suite under ASan + UBSan, but for the tests labelled `script` (the
# plots, the download and forecast mirrors, the browser page: Python or
# Chromium drive them, and their sabat runs are those the C++ tests of the
# commands make too), which the main suite runs: about 130 s of the stage's
# 360 s, most of it Python's. ecCodes' own allocations, which it
# leaves behind when a corrupt message ends in its assertion handler, are
# suppressed as leaks on purpose (src/atmosphere/grid_grib.cpp); LeakSanitizer
# would still write the count of what it suppressed into the report folder,
# which is no report: print_suppressions=0. Every sanitizer report, of a test or of
# a sabat process a test starts, is written to build-asan/sanitizer-reports/
# and fails the stage, whatever the exit code the test expected; a report
# also ends its process (-fno-sanitize-recover=all, halt_on_error) with
# exit code 86, which no test expects.
if [ "$SANITIZE" != 0 ]; then
  stage "sanitizers (build-asan: the whole suite)"
  reports="$PWD/build-asan/sanitizer-reports"
  rm -rf "$reports" && mkdir -p "$reports"
  status=0
  (cd build-asan &&
    ASAN_OPTIONS="halt_on_error=1:exitcode=86:detect_leaks=1:log_path=$reports/asan" \
    UBSAN_OPTIONS="halt_on_error=1:exitcode=86:print_stacktrace=1:log_path=$reports/ubsan" \
    LSAN_OPTIONS="print_suppressions=0" \
    ctest --output-on-failure -j"$(nproc)" --timeout 1800 -LE script) || status=$?
  if [ -n "$(ls -A "$reports")" ]; then
    for f in "$reports"/*; do echo "== $f"; head -40 "$f"; done
    echo "sabat test: sanitizer reports in $reports"
    status=1
  fi
  stage_done "sanitizer stage"
  [ $status = 0 ] || exit 1
fi

# Short fuzz runs: every target from its seed corpus (tests/fuzz/corpus).
if [ "$FUZZ" != 0 ]; then
  stage "fuzzing (build-asan: every target ${SABAT_FUZZ_RUNS:-50000} runs, seed ${SABAT_FUZZ_SEED:-1})"
  # A fresh corpus each time: with the same seed, the same inputs.
  rm -rf build-asan/fuzz-work
  bash scripts/fuzz.sh build-asan --runs "${SABAT_FUZZ_RUNS:-50000}" --seed "${SABAT_FUZZ_SEED:-1}"
  stage_done "fuzz stage"
fi

stage "main suite (build-ci)"
status=0
(cd build-ci && ctest --output-on-failure -j"$(nproc)" --timeout 900) || status=$?
stage_done "main suite"

# What the hand-written numerics buy: each routine against the library call
# it stands in for, one call in a dependent chain (benchmarks/
# bench_numerics.cpp, the median of 3 runs; a benchmark, it fails nothing).
if [ -x build-ci/benchmarks/bench_numerics ]; then
  stage "numerics speed (build-ci: kernel against library, CPU ns per call)"
  build-ci/benchmarks/bench_numerics --benchmark_min_time=0.1 --benchmark_repetitions=3 \
    --benchmark_report_aggregates_only=true 2> /dev/null |
    awk '/_median/ { n = $1; sub(/^BM_/, "", n); sub(/_median$/, "", n); split(n, p, "_");
                     per = (p[1] ~ /Throughput$/) ? 256 : 1; t[p[1], p[2]] = $4 / per; names[p[1]] = 1 }
         END { for (n in names) printf "sabat test: %-18s kernel %6.2f ns, library %6.2f ns: %.2fx\n",
                                       n, t[n, "Kernel"], t[n, "Library"], t[n, "Library"] / t[n, "Kernel"] }' |
    sort || true
  stage_done "numerics speed"
fi
echo "sabat test: all stages took $(( $(date +%s) - start_all )) s"
exit $status
