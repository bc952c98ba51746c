#!/usr/bin/env bash
# Memory and time of a long flight through a big gridded forecast: the
# sliding window over valid times (docs/gridded-weather.md, "Memory").
#   scripts/bench-window.sh [SABAT_BINARY] [DATA_DIR] [OLD_TIMES]
# DATA_DIR holds the SYNTHETIC GEFS-like forecast of scripts/make-gefs-like.py
# (0.5 deg southern hemisphere, 26 levels to 10 hPa, 120 valid times 6 h
# apart, 3 members, one GRIB2 file per member and time, 7.7 GB); it is made
# there when missing (about 20 min of CPU). Each run is `sabat fly` under
# /usr/bin/time -v (peak RSS, wall and CPU time):
#   new: a flight from McMurdo (77.85 S, 166.67 E, 2011-01-15 12 UTC) of at
#        most 30 days through all 360 files, member 0 flown: the default keys
#        (max_grid_mb = 4000, window_slabs = 8), so windowed (this zero-
#        pressure balloon spends its ballast on the daily sun cycle and
#        lands after 11 days);
#   walk: bench_window_walk, the air along a circumpolar track at 31 km
#        for the whole 30 days (all 120 valid times) through the same files;
#   old vs new: the same flight through the first OLD_TIMES (default 20)
#        valid times of member 0 alone, max_grid_mb = 1000000 (the whole
#        dataset in memory: the path before the window, bitwise unchanged)
#        against max_grid_mb = 0 (the window), and the two outputs compared.
# Not a test: it takes minutes and gigabytes. Needs python3-eccodes,
# python3-numpy and python3-h5py.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="$(realpath "${1:-$here/build/sabat}")"
data="$(realpath -m "${2:-${TMPDIR:-/tmp}/gefs-like}")"
old_times="${3:-20}"
if [ ! -f "$data/gep02.t12z.pgrb2.0p50.f714" ]; then
  /usr/bin/python3 "$here/scripts/make-gefs-like.py" "$data" --times 120 --members 3 >/dev/null
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

# flight FILE_LIST_TOML EXTRA_KEYS SECONDS: writes $out/flight.toml
flight() {
  cat >"$out/flight.toml" <<EOF
# The SYNTHETIC GEFS-like data of scripts/make-gefs-like.py: not real weather.
name = "McMurdo 2011-01-15 12 UTC, 30-day circumpolar float (synthetic GEFS-like)"

[launch]
time = "2011-01-15T12:00:00Z"
latitude_deg = -77.85   # McMurdo
longitude_deg = 166.67
elevation_m = 10.0

[atmosphere]
model = "grid"
$1
member = 0
$2

[balloon]
volume_m3 = 340000.0
film_mass_kg = 1400.0
c_add = 0.5

[payload]
mass_kg = 800.0

[ballast]
mass_kg = 4500.0   # all of it is dropped: the flight lands after 11 days
reserve_kg = 50.0

[[ballast.rule]]
type = "floor"
altitude_m = 20000.0

[gas]
free_lift = 0.12

[drag]
model = "per-axis"

[thermal]
model = "farley"
albedo = 0.8    # Antarctic snow and ice

[termination]
max_flight_time_s = $3

[integrator]
output_interval_s = 600.0
EOF
}

# run NAME: sabat fly under /usr/bin/time -v; prints peak RSS, wall, CPU and the end of the flight
run() {
  /usr/bin/time -v "$bin" fly "$out/flight.toml" -o "$out/$1.h5" >"$out/$1.log" 2>"$out/$1.time" || {
    cat "$out/$1.log" "$out/$1.time"; exit 1; }
  local rss wall user sys
  rss=$(awk -F': ' '/Maximum resident set size/ {printf "%.0f", $2 / 1024}' "$out/$1.time")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$out/$1.time")
  user=$(awk -F': ' '/User time/ {print $2}' "$out/$1.time")
  sys=$(awk -F': ' '/System time/ {print $2}' "$out/$1.time")
  printf '%-34s peak RSS %6s MB, wall %s, CPU %s s user + %s s system\n' "$1" "$rss" "$wall" "$user" "$sys"
  /usr/bin/python3 - "$out/$1.h5" <<'EOF'
import sys, h5py
s = h5py.File(sys.argv[1])["summary"]
status = s.attrs["status"]
status = status.decode() if isinstance(status, bytes) else status
keys = ("flight_time", "final_altitude", "float_altitude", "ballast_dropped", "landing_latitude",
        "landing_longitude")
print("    status", status + ",", ", ".join(f"{k} {float(s[k][()]):.6g}" for k in keys if k in s))
EOF
}

echo "sabat: $bin; data: $data"
flight "glob = \"$data/gep*\"" "" 2592000
run "new-30d-120t-3m-window"
walk="$(dirname "$bin")/benchmarks/bench_window_walk"
if [ -x "$walk" ]; then
  /usr/bin/time -v "$walk" "$data/gep*" 30 2>"$out/walk.time" | tail -1
  awk -F': ' '/Maximum resident/ {printf "    walk: peak RSS %.0f MB", $2 / 1024} /Elapsed/ {printf ", wall %s\n", $2}' "$out/walk.time"
fi

list=$(ls "$data"/gep00.t12z.pgrb2.0p50.f* | sort | head -n "$old_times" |
       awk 'BEGIN {printf "files = ["} {printf "%s\"%s\"", (NR > 1 ? ", " : ""), $0} END {printf "]"}')
days=$(( (old_times - 1) / 4 ))
flight "$list" "max_grid_mb = 1000000.0" "$(( (old_times - 1) * 21600 ))"
run "old-${days}d-${old_times}t-1m-whole"
flight "$list" "max_grid_mb = 0.0" "$(( (old_times - 1) * 21600 ))"
run "new-${days}d-${old_times}t-1m-window"
# Every dataset bit for bit; the attributes but those naming the command, the
# configuration (max_grid_mb differs) and the data's description ("sliding window").
/usr/bin/python3 - "$out/old-${days}d-${old_times}t-1m-whole.h5" \
  "$out/new-${days}d-${old_times}t-1m-window.h5" <<'EOF'
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1]), h5py.File(sys.argv[2])
skip = {"atmosphere", "command_line", "config_file", "config_toml", "created", "date_created",
        "history", "wall_s", "run_wall_s", "sabat_version", "git_describe",
        "DIMENSION_LIST", "REFERENCE_LIST"}  # the last two: references into each file
def equal(x, y):
    x, y = np.asarray(x), np.asarray(y)
    if x.dtype.kind == "O":  # variable-length strings
        return x.shape == y.shape and all(p == q for p, q in zip(x.ravel(), y.ravel()))
    return x.shape == y.shape and x.tobytes() == y.tobytes()
bad = []
def visit(name, x):
    y = b.get(name)
    if y is None:
        bad.append(name); return
    if isinstance(x, h5py.Dataset) and not equal(x[()], y[()]):
        bad.append(name)
    for k, v in x.attrs.items():
        if k not in skip and not equal(v, y.attrs.get(k)):
            bad.append(name + "@" + k)
visit("/", a)
a.visititems(visit)
print("old and new outputs:", "bitwise equal" if not bad else "differ in " + ", ".join(bad))
EOF
