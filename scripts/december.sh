#!/usr/bin/env bash
# The main job: the December ensemble study from Ny-Alesund on the shipped
# soundings (1 000 flights of 10 h), its comparison with the SABAT paper,
# and its plots. Installs what is missing and builds first.
#   bash scripts/december.sh [OUTPUT_FOLDER]      (default: out/)
# Environment (optional):
#   SABAT_BINARY=PATH  use this sabat executable; no set-up, no build
#   SABAT_MEMBERS=N    fly N members instead of the files' 1 000 (a quick look)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out}"
sabat="${SABAT_BINARY:-}"
if [ -n "$sabat" ] && [ ! -x "$sabat" ]; then
  echo "december.sh: SABAT_BINARY=$sabat: not an executable file (expected the path of a built sabat)" >&2
  exit 2
fi
case "${SABAT_MEMBERS:-1}" in
  ''|*[!0-9]*|0)
    echo "december.sh: SABAT_MEMBERS=${SABAT_MEMBERS}: expected a whole number of members >= 1" >&2
    exit 2 ;;
esac
if [ -z "$sabat" ]; then
  bash scripts/setup.sh
  sabat=./build/sabat
fi
members=()
if [ -n "${SABAT_MEMBERS:-}" ]; then members=(--members "$SABAT_MEMBERS"); fi
mkdir -p "$out"
"$sabat" ensemble ensembles/ny-alesund-december.toml "${members[@]}" \
  -o "$out/december.h5" --summary-json "$out/december.json"
# The same study with no air above each sounding's top (paper mode, README).
"$sabat" ensemble ensembles/ny-alesund-december-paper.toml "${members[@]}" \
  -o "$out/december-paper.h5" --summary-json "$out/december-paper.json"
sh scripts/sabat-plot bands "$out/december.h5" -o "$out/december-bands.png"
landed=$(/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1]))["landing_distance_km"]; print(d["n"] if d else 0)' "$out/december.json")
if [ "$landed" -gt 0 ]; then
  sh scripts/sabat-plot landing "$out/december.h5" -o "$out/december-landing.png"
else
  echo "No landing map: no member came down within the 10 h flights (polar night; see README)."
fi
sh scripts/sabat-plot sensitivity "$out/december.h5" -o "$out/december-sensitivity.png"
echo
echo "December study written to $out/: december.h5 (all statistics), december.json (summary),"
echo "december-paper.h5 and december-paper.json (the paper mode: no air above the sounding tops),"
echo "december-bands.png (altitude and vertical speed bands), december-sensitivity.png, and"
echo "december-landing.png when members came down."
