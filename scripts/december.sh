#!/usr/bin/env bash
# The main job: the December ensemble study from Ny-Alesund on the shipped
# soundings (1 000 flights of 10 h), its comparison with the SABAT paper,
# the same study with a cut-down after 10 h and the parachute descent (where
# the balloon lands and how sure that is: mean point, CEP50/CEP90, ellipses,
# land or sea), and the plots. Installs what is missing and builds first.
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
  # The executable first (the Python module is built at the end: the
  # first result does not wait for it).
  SABAT_PYTHON_MODULE=0 bash scripts/setup.sh
  sabat=./build/sabat
fi
members=()
if [ -n "${SABAT_MEMBERS:-}" ]; then members=(--members "$SABAT_MEMBERS"); fi
mkdir -p "$out"
"$sabat" ensemble ensembles/ny-alesund-december.toml "${members[@]}" \
  -o "$out/december.h5" --summary-json "$out/december.json"
# The same study with no air above each sounding's top (paper mode, docs/studies.md).
"$sabat" ensemble ensembles/ny-alesund-december-paper.toml "${members[@]}" \
  -o "$out/december-paper.h5" --summary-json "$out/december-paper.json"
# The same study as operations fly it: cut down after the 10 h, down under
# the parachute (docs/studies.md).
"$sabat" ensemble ensembles/ny-alesund-december-cutdown.toml "${members[@]}" \
  -o "$out/december-cutdown.h5" --summary-json "$out/december-cutdown.json"
sh scripts/sabat-plot bands "$out/december.h5" -o "$out/december-bands.png"
sh scripts/sabat-plot landing "$out/december-cutdown.h5" -o "$out/december-landing.png"
sh scripts/sabat-plot sensitivity "$out/december.h5" -o "$out/december-sensitivity.png"
echo
/usr/bin/python3 - "$out/december-cutdown.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
z = s["landing_zone"]
print(f"Where it lands (cut down after 10 h, {s['n_members']} members, {z['n']} on the ground):")
print(f"  mean landing point  {z['mean_lat_deg']:.2f} N {z['mean_lon_deg']:.2f} E")
print(f"  CEP50 / CEP90       {z['cep50_km']:.0f} km / {z['cep90_km']:.0f} km "
      "(half / nine in ten of the landings within this distance of the mean point)")
for e in z["ellipses"][:2]:
    print(f"  {e['sigma']:.0f}-sigma ellipse     {e['semi_major_km']:.0f} km x {e['semi_minor_km']:.0f} km "
          f"(semi-axes), major axis {e['azimuth_deg']:.0f} deg from north")
if z.get("land_fraction") is not None:
    print(f"  on land             {z['n_on_land']} of {z['n_judged']} ({100 * z['land_fraction']:.0f} %), "
          f"at sea {z['n_at_sea']} (GSHHG shorelines)")
PY
echo
echo "December study written to $out/: december.h5 (all statistics), december.json (summary),"
echo "december-paper.h5 and december-paper.json (the paper mode: no air above the sounding tops),"
echo "december-cutdown.h5 and december-cutdown.json (cut down after 10 h: the landings),"
echo "december-bands.png (altitude and vertical speed bands), december-sensitivity.png, and"
echo "december-landing.png (the landing map of the cut-down study)."
if [ -z "${SABAT_BINARY:-}" ]; then
  # The set-up's last part, now that the results are out: the Python module
  # (docs/python.md).
  echo
  bash scripts/setup.sh
fi
