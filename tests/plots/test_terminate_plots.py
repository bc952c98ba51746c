"""sabat-plot terminate on a small real cut-down plan: a twin flight's first
hour of telemetry (a member of the shipped December study drawn with another
seed), tracked with 16 particles and planned every hour for 4 h."""

import os
import unittest

import h5py
import numpy as np

import common
from common import SABAT_PLOT, run

from sabatplot import terminate as tplot  # noqa: E402

ENSEMBLES = os.path.join(common.SOURCE, "ensembles")

#: The shipped December study as 5 h flights with stored tracks (60 s).
TWIN_TOML = """\
name = "December twin"
members = {members}
seed = {seed}
duration_s = 18000.0
flight = "{ensembles}/isa-per-axis.toml"

[soundings]
folder = "{soundings}"
months = [12]
hours = [12]
draw = "each"

[statistics]
grid_step_s = 60.0
discard_landed_before_s = 0.0
max_failed_fraction = 0.5
tracks = true

[[uncertain]]
name = "gas.free_lift"
distribution = "truncated-normal"
mean = 0.16
sigma = 0.015
min = 0.10
max = 0.22
"""


def write_toml(folder, name, members, seed):
    path = os.path.join(folder, name)
    with open(path, "w") as f:
        f.write(TWIN_TOML.format(members=members, seed=seed, ensembles=ENSEMBLES,
                                 soundings=os.path.join(common.SOURCE, "soundings", "ny-alesund")))
    return path


def make_track(folder):
    """The truth: member 2 of a 4-member ensemble (seed 99); its first hour as
    telemetry every 60 s; `sabat track --terminate` with 16 particles (seed 7).
    Returns the track file."""
    truth_toml = write_toml(folder, "truth.toml", 4, 99)
    truth = os.path.join(folder, "truth.h5")
    r = run([common.sabat_binary(), "ensemble", truth_toml, "-o", truth, "--quiet",
             "--threads", "2"])
    if r.returncode != 0:
        raise RuntimeError(f"sabat ensemble failed ({r.returncode}): {r.stderr}")
    k = 2
    with h5py.File(truth, "r") as f:
        t = f["tracks/t_s"][:]
        lat, lon, alt = (f[f"tracks/{v}"][k] for v in ("lat_deg", "lon_deg", "altitude_m"))
        launch = float(f["members/launch_time_unix"][k])
    csv = os.path.join(folder, "twin.csv")
    with open(csv, "w") as f:
        f.write("time,latitude_deg,longitude_deg,altitude_m\n")
        for i in np.flatnonzero((t <= 3600.0) & np.isfinite(alt)):
            f.write(f"{launch + t[i]:.0f},{lat[i]:.6f},{lon[i]:.6f},{alt[i]:.1f}\n")
    out = os.path.join(folder, "track.h5")
    r = run([common.sabat_binary(), "track", write_toml(folder, "ens.toml", 16, 7), csv, "-o", out,
             "--quiet", "--threads", "2", "--terminate", "--every-min", "60", "--horizon-h", "4",
             "--recovery", os.path.join(ENSEMBLES, "svalbard-recovery.geojson"),
             "--recovery-point", "78.2232,15.6267", "--max-risk", "0.5"])
    if r.returncode != 0 or not os.path.exists(out):
        raise RuntimeError(f"sabat track failed ({r.returncode}): {r.stderr}")
    return out


class TerminatePlotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = common.tempdir()
        cls.dir = cls.tmp.name
        cls.h5 = make_track(cls.dir)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_plotted_values_equal_the_file(self):
        plot = tplot.plot_terminate(self.h5)
        d = plot.data
        with h5py.File(self.h5, "r") as f:
            g = f["track/terminate"]
            t = g["cutdown_time_unix"][:]
            self.assertEqual(len(t), 5, "now and every hour for 4 h")
            self.assertTrue(np.all(np.diff(t) > 0), "stored in time order")
            now = float(f["track/now_unix"][()])
            self.assertAlmostEqual(t[0], now)
            np.testing.assert_array_equal(d["cutdown_time_unix"], t)
            np.testing.assert_array_equal(d["risk"], g["risk"][:])
            np.testing.assert_array_equal(d["risk_lo"], g["risk_lo"][:])
            np.testing.assert_array_equal(d["risk_hi"], g["risk_hi"][:])
            np.testing.assert_array_equal(d["parts"]["p_outside_recovery"],
                                          g["p_outside_recovery"][:])
            np.testing.assert_array_equal(d["parts"]["not_landed"], 1.0 - g["p_landed"][:])
            self.assertNotIn("p_forbidden", d["parts"], "no forbidden zone given: not drawn")
            self.assertTrue(np.all(np.isnan(g["p_forbidden"][:])))
            self.assertEqual(d["max_risk"], 0.5)
            last = int(g.attrs["last_safe_index"])
            self.assertEqual(d["last_safe"], last)
            # The ranked table: `ranked` lists candidates by risk (then distance).
            ranked = g["ranked"][:]
            self.assertTrue(np.all(np.diff(g["risk"][:][ranked]) >= 0))
            np.testing.assert_array_equal(g["rank"][:][ranked], np.arange(1, len(t) + 1))
            risk, lo, hi = g["risk"][:], g["risk_lo"][:], g["risk_hi"][:]
            # (a risk is a sum of weights: 1 up to rounding)
            self.assertTrue(np.all((lo <= risk + 1e-12) & (risk <= hi + 1e-12) & (lo >= 0)
                                   & (hi <= 1)), (lo, risk, hi))
            # The risk is at least each of its parts.
            for k in ("p_outside_recovery",):
                self.assertTrue(np.all(risk >= g[k][:] - 1e-12))
        # The plan has a safe and an unsafe candidate (the balloon drifts out
        # of the recovery zone): the mark is at the last safe one.
        self.assertGreaterEqual(last, 0)
        self.assertTrue(np.any(risk > 0.5), risk)
        self.assertEqual(d["last_safe_time"], d["cutdown_time"][last])
        ax = plot.figure.axes[0]
        lines = {ln.get_gid(): ln for ln in ax.get_lines()}
        np.testing.assert_array_equal(lines["risk"].get_ydata(), d["risk"])
        np.testing.assert_array_equal(lines["risk"].get_xdata(), d["time_num"])
        np.testing.assert_array_equal(lines["p_outside_recovery"].get_ydata(),
                                      d["parts"]["p_outside_recovery"])
        np.testing.assert_array_equal(lines["threshold"].get_ydata(), [0.5, 0.5])
        self.assertEqual(lines["last_safe"].get_xdata()[0], d["time_num"][last])
        band = [c for c in ax.collections if c.get_gid() == "risk_interval"]
        self.assertEqual(len(band), 1)
        self.assertIn("UTC", ax.get_xlabel())
        self.assertIn("probability", ax.get_ylabel())
        # The legend is outside the data (right of the axes).
        plot.figure.canvas.draw()
        renderer = plot.figure.canvas.get_renderer()
        legend = ax.get_legend().get_window_extent(renderer)
        self.assertGreaterEqual(legend.x0, ax.get_window_extent(renderer).x1)
        self.assertLessEqual(legend.x1, plot.figure.bbox.x1)
        png = os.path.join(self.dir, "terminate.png")
        r = run([SABAT_PLOT, "terminate", self.h5, "-o", png])
        self.assertEqual(r.returncode, 0, r.stderr)
        w, h = common.png_size(png)
        self.assertEqual((w, h), (1100, 560))
        self.assertGreater(os.path.getsize(png), 20000)

    def test_a_track_without_a_plan_says_so(self):
        plain = os.path.join(self.dir, "plain.h5")
        with h5py.File(self.h5, "r") as src, h5py.File(plain, "w") as dst:
            for k, v in src.attrs.items():
                dst.attrs[k] = v
            for k in src:
                src.copy(k, dst)
            del dst["track/terminate"]
        r = run([SABAT_PLOT, "terminate", plain, "-o", os.path.join(self.dir, "x.png")])
        self.assertEqual(r.returncode, 2)
        self.assertIn("--terminate", r.stderr)
        self.assertNotIn("Traceback", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "x.png")))


if __name__ == "__main__":
    unittest.main()
