"""The README's main command, scripts/december.sh, run end to end on a small
ensemble (SABAT_MEMBERS) with the suite's binary (SABAT_BINARY, so no set-up
or build): it must finish with exit code 0 and write the files it announces,
with the December study's physics in them.

Reference values (README, "The December study", 1 000 members, seed
20191215): float altitude 30.4 +- 0.1 km (1 sigma 0.12 km) in the default
mode; in the paper mode (no air above the sounding tops) about a fifth of
the members level off under their tops before full inflation, so its final
altitude is lower and far wider (29.8 +- 1.3 km).
"""

import json
import os
import subprocess
import sys
import tempfile

import h5py

from common import SOURCE, sabat_binary

MEMBERS = 24
PNG = b"\x89PNG\r\n\x1a\n"


def main():
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        env = dict(os.environ, SABAT_BINARY=sabat_binary(), SABAT_MEMBERS=str(MEMBERS),
                   MPLBACKEND="Agg")
        run = subprocess.run(["bash", os.path.join(SOURCE, "scripts", "december.sh"), out],
                             env=env, capture_output=True, text=True, timeout=300)
        if run.returncode != 0:
            print(run.stdout[-3000:], run.stderr[-3000:])
            sys.exit(f"december.sh exited with {run.returncode}")
        assert f"December study written to {out}/" in run.stdout, run.stdout[-2000:]

        for name in ("december.h5", "december.json", "december-paper.h5",
                     "december-paper.json", "december-bands.png", "december-sensitivity.png"):
            path = os.path.join(out, name)
            assert os.path.getsize(path) > 1000, f"{name} missing or nearly empty"
            if name.endswith(".png"):
                with open(path, "rb") as f:
                    assert f.read(8) == PNG, f"{name} is not a PNG"
        # The landing map exists exactly when a member came down.
        default = json.load(open(os.path.join(out, "december.json")))
        paper = json.load(open(os.path.join(out, "december-paper.json")))
        landed = default["landing_distance_km"]["n"]
        assert os.path.exists(os.path.join(out, "december-landing.png")) == (landed > 0)

        for s in (default, paper):
            assert s["n_members"] == MEMBERS and s["n_failed"] == 0, s
        # 24 members: the standard error of the mean float altitude is
        # 0.12 km / sqrt(24) = 0.025 km; +-0.2 km is 8 of them.
        fa = default["float_altitude_m"]["mean"]
        assert 30200.0 < fa < 30600.0, f"default float altitude {fa:.0f} m, expected 30.4 km"
        # The paper mode: same balloon, lower and wider at the end (its
        # 1 000-member sigma is 10x the default's; 3x is asked of 24 members).
        assert paper["final_altitude_m"]["mean"] < default["final_altitude_m"]["mean"]
        assert paper["final_altitude_m"]["std"] > 3 * default["final_altitude_m"]["std"], \
            (paper["final_altitude_m"], default["final_altitude_m"])

        # The HDF5 file holds what the summary says (same run, same members).
        with h5py.File(os.path.join(out, "december.h5"), "r") as f:
            kept = f["members/kept"][...].astype(bool)
            fa_members = f["members/float_altitude_m"][...][kept]
            assert len(kept) == MEMBERS
            assert abs(fa_members.mean() - fa) < 1e-6 * fa, (fa_members.mean(), fa)
    print("december.sh: ok")


if __name__ == "__main__":
    main()
