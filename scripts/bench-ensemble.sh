#!/usr/bin/env bash
# Ensemble speed: flights per second, flight-hours simulated per core-second,
# and the speed-up from 1 to 2 threads, for the December study.
#   scripts/bench-ensemble.sh [SABAT_BINARY] [MEMBERS] [ENSEMBLE_FILE]
# Not a test: run it on an otherwise idle machine (a loaded machine lowers
# the parallel efficiency it reports).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${1:-$here/build/sabat}"
members="${2:-1000}"
file="${3:-$here/ensembles/ny-alesund-december.toml}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
wall() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_s'])" "$1"; }
for t in 1 2; do
  "$bin" ensemble "$file" --members "$members" --threads "$t" --quiet \
    -o "$tmp/b$t.h5" --summary-json "$tmp/b$t.json"
done
python3 - "$tmp/b1.json" "$tmp/b2.json" "$members" "$file" <<'PY'
import json, sys, re
b1, b2 = (json.load(open(f)) for f in sys.argv[1:3])
n = int(sys.argv[3])
text = open(sys.argv[4]).read()
m = re.search(r"^duration_s\s*=\s*([0-9.eE+]+)", text, re.M)
hours = float(m.group(1)) / 3600.0 if m else 10.0
for b in (b1, b2):
    t, w = b["threads"], b["wall_s"]
    print(f"threads {t}: {n} members in {w:.2f} s wall: {n / w:.1f} flights/s, "
          f"{n * hours / (w * t):.0f} flight-hours per core-second")
s = b1["wall_s"] / b2["wall_s"]
print(f"speed-up 1 -> 2 threads: {s:.2f} (parallel efficiency {100 * s / 2:.0f} %)")
print(f"projected 10 000 members on 2 threads: {10000 / n * b2['wall_s']:.0f} s wall")
PY
