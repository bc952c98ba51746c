#!/usr/bin/env bash
# The tracker's twin experiments (docs/tracking.md, "Validation"): hidden
# truths drawn from the ensemble's prior, their noisy telemetry, the tracker
# on the first hours. Usage:
#   scripts/twin-experiments.sh [BUILD_DIR] [TWINS] [PARTICLES] [HOURS]
# defaults: build-ci 50 100 1,2 on ensembles/ny-alesund-december.toml.
# Prints one CSV row per (twin, hours) and the summary lines (# ...).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build-ci}"
twins="${2:-50}"
particles="${3:-100}"
hours="${4:-1,2}"
cmake --build "$build" --target twin_experiments -j2 >/dev/null
exec "$build/benchmarks/twin_experiments" "$here/ensembles/ny-alesund-december.toml" \
  --twins "$twins" --members "$particles" --hours "$hours" --threads 2
