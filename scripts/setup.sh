#!/usr/bin/env bash
# Installs what sabat needs (Debian packages) when it is missing, then
# configures and builds sabat (Release) in ./build, or with --werror
# (warnings are errors, as in CI) in ./build-ci.
#   bash scripts/setup.sh [--werror]
# The user build (./build, the executable only) is a plain optimised
# Release build (-O2, no -ffast-math, no -march), the same as CI's: the
# quickest way to a first result. With SABAT_PGO=1 it is instead optimised
# with the profile of a training run and at link time (GCC -fprofile-use,
# -flto; the same results, bit for bit, 6-9 % faster, docs/performance.md):
# an instrumented sabat is built in build/pgo, flies a short training
# workload (a few hundred December and gridded-weather flights, a small
# window study) that writes its profile into build/pgo-data, and build/ is
# compiled with that profile. The training runs again only when the
# instrumented executable changed; a second run with no source change
# rebuilds nothing. The CI build (--werror) is a plain Release build.
# ccache is used when it is installed.
# Environment (optional, user build only):
#   SABAT_PGO=1   the profile-guided build (with LTO unless SABAT_LTO=0);
#                 0 (the default) without; any other value is refused (exit 2)
#   SABAT_LTO=1   link-time optimisation (default: 1 with SABAT_PGO=1, else 0)
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  g++ cmake make pkg-config git
  libeigen3-dev libhdf5-dev libtomlplusplus-dev libcli11-dev libfmt-dev
  libgeographiclib-dev librandom123-dev nlohmann-json3-dev zlib1g-dev
  libgtest-dev libbenchmark-dev libcpp-httplib-dev
  libeccodes-dev libeccodes-tools libnetcdf-dev netcdf-bin
  python3 python3-h5py python3-numpy python3-matplotlib python3-xarray python3-h5netcdf
  python3-eccodes
  gmt-gshhg-low
  python3-dev pybind11-dev python3-pybind11
  libcurl4-openssl-dev libssl-dev libzip-dev
  libboost-dev
  ccache
)
# CI (--werror, scripts/test.sh) also tests the MPI build unless
# SABAT_TEST_MPI=0 (docs/mpi.md).
if [ "${1:-}" = "--werror" ] && [ "${SABAT_TEST_MPI:-1}" != 0 ]; then
  PACKAGES+=(libopenmpi-dev openmpi-bin)
fi
# ... and the browser test of `sabat serve`'s page (docs/serve.md), unless
# SABAT_TEST_BROWSER=0: headless Chromium.
if [ "${1:-}" = "--werror" ] && [ "${SABAT_TEST_BROWSER:-1}" != 0 ]; then
  PACKAGES+=(chromium)
fi
# ... and runs the libFuzzer targets (docs/fuzzing.md) unless SABAT_TEST_FUZZ=0:
# clang with its sanitizer and libFuzzer runtimes and its OpenMP.
if [ "${1:-}" = "--werror" ] && [ "${SABAT_TEST_FUZZ:-1}" != 0 ]; then
  PACKAGES+=(clang-14 libclang-rt-14-dev libomp-14-dev)
fi
# ... and checks that the sources are formatted (tests/cli/check_format.py).
if [ "${1:-}" = "--werror" ]; then
  PACKAGES+=(clang-format-14)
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

# Rebuilds through ccache: with paths taken relative to the checkout, so
# that another clone of the same sources (a fresh CI clone) reuses the
# objects. No change to the objects themselves.
LAUNCHER=()
if command -v ccache > /dev/null 2>&1; then
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
  LAUNCHER=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi

WERROR=OFF
DIR=build
if [ "${1:-}" = "--werror" ]; then WERROR=ON; DIR=build-ci; fi
LOG="$DIR.log"
JOBS="$(nproc)"

if [ "$WERROR" = ON ]; then
  # With sabat-mpi (the distributed runs, docs/mpi.md) and its tests, unless
  # SABAT_TEST_MPI=0: two more objects and one more link, nothing else.
  MPI=ON
  if [ "${SABAT_TEST_MPI:-1}" = 0 ]; then MPI=OFF; fi
  cmake -S . -B "$DIR" -DCMAKE_BUILD_TYPE=Release -DSABAT_WERROR=ON -DSABAT_MPI="$MPI" "${LAUNCHER[@]}" > "$LOG" 2>&1 || { cat "$LOG"; exit 1; }
  # The CI build builds everything (tests, benchmarks).
  cmake --build "$DIR" -j"$JOBS" >> "$LOG" 2>&1 || { tail -60 "$LOG"; echo "sabat setup: build failed (full log: $LOG)"; exit 1; }
  echo "sabat setup: built $DIR/sabat"
  exit 0
fi

# The user build builds only the executable (its tests and benchmarks stay
# configured: `cmake --build build --target bench_ensemble`).
PGO_ON="${SABAT_PGO:-0}"
LTO_ON="${SABAT_LTO:-$PGO_ON}"
for pair in "SABAT_PGO=$PGO_ON" "SABAT_LTO=$LTO_ON"; do
  val="${pair#*=}"
  if [ "$val" != 0 ] && [ "$val" != 1 ]; then
    echo "sabat setup: ${pair%%=*}='$val': expected 0 (off) or 1 (on)" >&2
    exit 2
  fi
done
USER_OPTS=(-DCMAKE_BUILD_TYPE=Release -DSABAT_WERROR=OFF)
USER_OPTS+=("${LAUNCHER[@]}")
LTO=OFF
if [ "$LTO_ON" = 1 ]; then LTO=ON; fi
PGO=""
if [ "$PGO_ON" = 1 ]; then PGO=use; fi
DATA="$PWD/$DIR/pgo-data"

if [ "$PGO" = use ]; then
  # 1) The instrumented executable (no LTO: it only counts).
  PGO_DIR="$DIR/pgo"
  PGO_LOG="$DIR-pgo.log"
  cmake -S . -B "$PGO_DIR" "${USER_OPTS[@]}" -DSABAT_BUILD_TESTS=OFF -DSABAT_BUILD_BENCHMARKS=OFF -DSABAT_LTO=OFF -DSABAT_PGO=generate -DSABAT_PGO_DATA="$DATA" \
    > "$PGO_LOG" 2>&1 || { cat "$PGO_LOG"; exit 1; }
  cmake --build "$PGO_DIR" -j"$JOBS" --target sabat_cli >> "$PGO_LOG" 2>&1 \
    || { tail -60 "$PGO_LOG"; echo "sabat setup: instrumented build failed (full log: $PGO_LOG)"; exit 1; }
  # 2) Its training, when it is new: the hot paths users run (~20 s). The
  # outputs are thrown away; the profile (.gcda files) goes to $DATA. On 1
  # thread: the threads would contend for the same (atomic) counters, and
  # 2 threads took longer than 1 (December 2.4 s against 1.9 s, the window
  # study 24 s against 17 s); the counts are those of the same code paths.
  if [ ! -f "$DATA/trained.stamp" ] || [ "$PGO_DIR/sabat" -nt "$DATA/trained.stamp" ]; then
    echo "sabat setup: training the profile-guided build (~20 s, log: $PGO_LOG)"
    mkdir -p "$DATA"
    rm -f "$DATA"/*.gcda "$DATA/trained.stamp"
    TRAIN="$(mktemp -d)"
    trap 'rm -rf "$TRAIN"' EXIT
    train() {
      echo "+ $*" >> "$PGO_LOG"
      "$@" >> "$PGO_LOG" 2>&1 || { tail -30 "$PGO_LOG"; echo "sabat setup: training run failed (full log: $PGO_LOG)"; exit 1; }
    }
    train "$PGO_DIR/sabat" ensemble ensembles/ny-alesund-december.toml --members 200 --threads 1 --quiet \
      -o "$TRAIN/december.h5" --summary-json "$TRAIN/december.json"
    # 100 GFS members (2 s): with 10 the grid's path was too little of the
    # profile, and a GFS flight cost 1.59x a column flight instead of 1.54x
    # (scripts/bench-ensemble.sh --grid).
    train "$PGO_DIR/sabat" ensemble ensembles/gfs-2011-01-15-ensemble.toml --members 100 --threads 1 --quiet \
      -o "$TRAIN/gfs.h5"
    train "$PGO_DIR/sabat" window ensembles/ny-alesund-2019-window.toml --members 2 --threads 1 --quiet \
      -o "$TRAIN/window.h5" --csv "$TRAIN/window.csv"
    rm -rf "$TRAIN"
    touch "$DATA/trained.stamp"
  fi
fi

# 3) The optimised executable.
cmake -S . -B "$DIR" "${USER_OPTS[@]}" -DSABAT_LTO="$LTO" -DSABAT_PGO="$PGO" -DSABAT_PGO_DATA="$DATA" \
  > "$LOG" 2>&1 || { cat "$LOG"; exit 1; }
cmake --build "$DIR" -j"$JOBS" --target sabat_cli >> "$LOG" 2>&1 || { tail -60 "$LOG"; echo "sabat setup: build failed (full log: $LOG)"; exit 1; }
# 4) The Python module (docs/python.md): built in $DIR/python and made
# importable for this user by a .pth file in Python's user site folder
# (`import sabat` with /usr/bin/python3, no PYTHONPATH needed).
# SABAT_PYTHON_MODULE=0 skips it.
if [ "${SABAT_PYTHON_MODULE:-1}" != 0 ] && cmake --build "$DIR" --target help | grep sabat_python > /dev/null; then
  cmake --build "$DIR" -j"$JOBS" --target sabat_python >> "$LOG" 2>&1 || { tail -60 "$LOG"; echo "sabat setup: Python module build failed (full log: $LOG)"; exit 1; }
  site="$(/usr/bin/python3 -m site --user-site)"
  mkdir -p "$site" && echo "$PWD/$DIR/python" > "$site/sabat.pth"
  echo "sabat setup: built the Python module ($DIR/python/sabat; import sabat, via $site/sabat.pth)"
fi
how="Release"
if [ "$LTO" = ON ]; then how="$how, LTO"; fi
if [ "$PGO" = use ]; then how="$how, PGO"; fi
echo "sabat setup: built $DIR/sabat ($how)"
