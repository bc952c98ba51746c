#!/usr/bin/env bash
# Ensemble speed: flights per second, flight-hours simulated per core-second,
# and the speed-up from 1 to 2 threads, for the December study.
#   scripts/bench-ensemble.sh [SABAT_BINARY] [MEMBERS] [ENSEMBLE_FILE]
# Not a test: run it on an otherwise idle machine (a loaded machine lowers
# the parallel efficiency it reports).
#
# Grid mode: the cost of a flight through gridded weather against a sounding
# flight, in instructions (valgrind's callgrind: exact, independent of the
# machine's load, so valid on a busy machine too):
#   scripts/bench-ensemble.sh --grid [SABAT_BINARY]
# compares the GFS ensemble (ensembles/gfs-2011-01-15-ensemble.toml) with
# the December sounding ensemble (ensembles/ny-alesund-december.toml), the
# shipped examples, and with the same GFS ensemble flown through the
# Ny-Alesund sounding of 2019-01-15 12 UTC (the same balloon, polar night,
# cut-down and descent: the same flights through one column). Each runs on
# 1 thread with 1 and with 11 members; per flight = (I(11) - I(1)) / 10,
# which leaves out the loading (the GRIB file, the soundings) and the
# start-up; per right-hand-side evaluation = (I(11) - I(1)) / (E(11) -
# E(1)), E the sum of the members' rhs_evaluations. Needs valgrind and
# python3 with h5py. Takes several minutes.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
if [ "${1:-}" = "--grid" ]; then
  shift
  bin="${1:-$here/build/sabat}"
  grid="$here/ensembles/gfs-2011-01-15-ensemble.toml"
  snd="$here/ensembles/ny-alesund-december.toml"
  command -v valgrind >/dev/null || { echo "bench-ensemble.sh: valgrind not found"; exit 2; }
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' EXIT
  # The GFS ensemble's flights through one sounding column.
  column="$here/soundings/ny-alesund/ID_01004_201901151200.txt"
  sed -e '/^\[atmosphere\]/,/^\[balloon\]/{/^\[balloon\]/!d}' \
    -e "s|^\[balloon\]|[atmosphere]\nmodel = \"sounding\"\nfile = \"$column\"\n\n[balloon]|" \
    -e 's|2011-01-15T12:00:00Z|2019-01-15T12:00:00Z|' \
    "$here/ensembles/gfs-2011-01-15.toml" >"$tmp/column-flight.toml"
  sed -e "s|^flight = .*|flight = \"$tmp/column-flight.toml\"|" "$grid" >"$tmp/column.toml"
  printf '\n[soundings]\nglob = "%s"\n' "$column" >>"$tmp/column.toml"
  for kind in grid snd column; do
    file="$grid"; [ "$kind" = snd ] && file="$snd"; [ "$kind" = column ] && file="$tmp/column.toml"
    for n in 1 11; do
      valgrind --tool=callgrind --callgrind-out-file="$tmp/$kind-$n.cg" "$bin" ensemble "$file" \
        --members "$n" --threads 1 --quiet -o "$tmp/$kind-$n.h5" >/dev/null 2>"$tmp/vg.log" ||
        { cat "$tmp/vg.log"; exit 1; }
    done
  done
  py=python3
  python3 -c 'import h5py' 2>/dev/null || py=/usr/bin/python3  # the system's, with python3-h5py
  "$py" - "$tmp" <<'PY'
import sys
import h5py
tmp = sys.argv[1]
names = {"grid": "GFS ensemble", "snd": "December sounding ensemble",
         "column": "GFS ensemble through the 2019-01-15 12 UTC sounding"}
def instructions(f):  # callgrind's "summary:" line: total Ir
    for line in open(f):
        if line.startswith("summary:"):
            return int(line.split()[1])
    raise SystemExit(f"no summary in {f}")
def evaluations(f):
    with h5py.File(f, "r") as h:
        return int(h["members/rhs_evaluations"][()].sum())
cost = {}
for k in ("grid", "snd", "column"):
    di = instructions(f"{tmp}/{k}-11.cg") - instructions(f"{tmp}/{k}-1.cg")
    de = evaluations(f"{tmp}/{k}-11.h5") - evaluations(f"{tmp}/{k}-1.h5")
    cost[k] = (di / 10, de / 10, di / de)
    print(f"{names[k]}: {di / 10 / 1e6:.2f} M instructions per flight, "
          f"{de / 10:.0f} evaluations per flight, {di / de:.0f} instructions per evaluation")
g = cost["grid"]
for k in ("snd", "column"):
    s = cost[k]
    print(f"GFS / {names[k]}: {g[0] / s[0]:.2f}x per flight, {g[1] / s[1]:.2f}x the "
          f"evaluations, {g[2] / s[2]:.2f}x per evaluation")
PY
  exit 0
fi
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
