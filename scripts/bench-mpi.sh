#!/usr/bin/env bash
# MPI scaling of the December study: one process, then 1 and 2 MPI ranks of
# one thread each, with the MPI build (docs/mpi.md). Prints the load, the
# flight-loop wall time (summary JSON wall_s: from the start of the blocks to
# the last block received on rank 0), the whole command's elapsed time, each
# rank's own loop time, and checks that the files are the same bitwise.
#   scripts/bench-mpi.sh [SABAT_MPI_BINARY] [MEMBERS] [ENSEMBLE_FILE]
# Not a test: run it on an otherwise idle machine.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${1:-$here/build-mpi/sabat-mpi}"
members="${2:-2000}"
file="${3:-$here/ensembles/ny-alesund-december.toml}"
mpirun=(mpirun --allow-run-as-root --oversubscribe)
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
run() {  # tag command...
  local tag="$1"; shift
  local t0 t1
  t0=$(date +%s.%N)
  "$@" ensemble "$file" --members "$members" --threads 1 --quiet \
    -o "$tmp/$tag.h5" --summary-json "$tmp/$tag.json"
  t1=$(date +%s.%N)
  echo "$t0 $t1" > "$tmp/$tag.time"
}
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)  ($(nproc) cores)"
run single "$bin"
run np1 "${mpirun[@]}" -np 1 "$bin"
run np2 "${mpirun[@]}" -np 2 "$bin"
echo "load after:  $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/python3 - "$tmp" "$members" <<'PY'
import json, os, sys
tmp, n = sys.argv[1], int(sys.argv[2])
base = None
for tag, what in (("single", "1 process (no MPI)"), ("np1", "mpirun -np 1"), ("np2", "mpirun -np 2")):
    j = json.load(open(os.path.join(tmp, tag + ".json")))
    t0, t1 = map(float, open(os.path.join(tmp, tag + ".time")).read().split())
    w = j["wall_s"]
    base = base or w
    ranks = "  ".join(f"rank {r['rank']}: {r['members']} in {r['wall_s']:.2f} s" for r in j.get("ranks", []))
    print(f"{what:<20} x 1 thread: loop {w:6.2f} s ({n / w:6.1f} flights/s, speed-up {base / w:4.2f}), "
          f"command {t1 - t0:6.2f} s   {ranks}")
PY
for tag in np1 np2; do
  /usr/bin/python3 "$here/tests/mpi/compare_h5.py" "$tmp/single.h5" "$tmp/$tag.h5" | sed "s/^/$tag vs single: /"
done
