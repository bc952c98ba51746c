"""sabat-plot bands / landing / sensitivity on a small real ensemble."""

import os
import unittest

import h5py
import numpy as np

import common
from common import SABAT_PLOT, run

from sabatplot import ensemble as eplot  # noqa: E402

ENSEMBLE_TOML = """\
name = "test ensemble"
members = 26
seed = 7
duration_s = 10800.0
flight = "{flight}"

[soundings]
folder = "{soundings}"
months = [12]
hours = [12]
draw = "each"

[statistics]
grid_step_s = 60.0
percentiles = [5, 16, 50, 84, 95]
discard_landed_before_s = 0.0
max_failed_fraction = 0.1
landing_cell_km = 5.0
tracks = true

[[uncertain]]
name = "gas.free_lift"
distribution = "truncated-normal"
mean = 0.16
sigma = 0.015
min = 0.10
max = 0.22

[[uncertain]]
name = "payload.mass_kg"
distribution = "normal"
mean = 2000.0
sigma = 40.0
"""


def make_ensemble(folder):
    """A 26-member ensemble of 1.5 h flights cut down at 1.5 h, on the shipped soundings."""
    flight = os.path.join(folder, "cut.toml")
    with open(flight, "w") as f:
        f.write(common.SHORT_FLIGHT_TOML.format(drag="per-axis").replace(
            "max_flight_time_s = 3600.0", "max_flight_time_s = 10800.0\ncutdown_time_s = 5400.0"))
    toml = os.path.join(folder, "ens.toml")
    with open(toml, "w") as f:
        f.write(ENSEMBLE_TOML.format(flight=flight,
                                     soundings=os.path.join(common.SOURCE, "soundings", "ny-alesund")))
    out = os.path.join(folder, "ens.h5")
    r = run([common.sabat_binary(), "ensemble", toml, "-o", out, "--quiet", "--threads", "2"])
    if r.returncode != 0 or not os.path.exists(out):
        raise RuntimeError(f"sabat ensemble failed ({r.returncode}): {r.stderr}")
    return out


class EnsemblePlotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = common.tempdir()
        cls.dir = cls.tmp.name
        cls.h5 = make_ensemble(cls.dir)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_bands_equal_hdf5_statistics(self):
        plot = eplot.plot_bands(self.h5)
        with h5py.File(self.h5, "r") as f:
            ts = f["timeseries"]
            pct = list(ts["percentiles"][:])
            i5, i95 = pct.index(5.0), pct.index(95.0)
            for key, scale in (("altitude", 1000.0), ("v_up", 1.0)):
                mean, std = ts[f"{key}_mean"][:], ts[f"{key}_std"][:]
                pm = ts[f"{key}_percentiles"][:]
                np.testing.assert_array_equal(plot.data[f"{key}_mean"], mean / scale)
                np.testing.assert_array_equal(plot.data[f"{key}_plus_1sigma"], (mean + std) / scale)
                np.testing.assert_array_equal(plot.data[f"{key}_minus_1sigma"], (mean - std) / scale)
                np.testing.assert_array_equal(plot.data[f"{key}_p05"], pm[:, i5] / scale)
                np.testing.assert_array_equal(plot.data[f"{key}_p95"], pm[:, i95] / scale)
            n_kept = int(f.attrs["n_kept"])
            kept_rows = np.flatnonzero(f["members/kept"][:] > 0)[:20]
            np.testing.assert_array_equal(plot.data["track_altitude_km"],
                                          f["tracks/altitude_m"][:][kept_rows] / 1000.0)
        # What is on the axes: the mean line and the band polygon.
        ax = plot.figure.axes[0]
        mean_line = [ln for ln in ax.get_lines() if ln.get_gid() == "altitude_mean"][0]
        np.testing.assert_allclose(mean_line.get_ydata(), plot.data["altitude_mean"])
        band = [c for c in ax.collections if c.get_gid() == "altitude_1sigma"][0]
        verts = band.get_paths()[0].vertices
        finite = np.isfinite(plot.data["altitude_plus_1sigma"])
        self.assertAlmostEqual(np.nanmax(verts[:, 1]), np.max(plot.data["altitude_plus_1sigma"][finite]))
        self.assertAlmostEqual(np.nanmin(verts[:, 1]), np.min(plot.data["altitude_minus_1sigma"][finite]))
        self.assertIn(f"{n_kept} of", plot.figure._suptitle.get_text())
        png = os.path.join(self.dir, "bands.png")
        r = run([SABAT_PLOT, "bands", self.h5, "-o", png])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(common.png_size(png), (1100, 900))

    def test_landing_map(self):
        plot = eplot.plot_landing(self.h5)
        with h5py.File(self.h5, "r") as f:
            lg = f["landing"]
            np.testing.assert_array_equal(plot.data["east_km"], lg["east_km"][:])
            np.testing.assert_array_equal(plot.data["north_km"], lg["north_km"][:])
            np.testing.assert_array_equal(plot.data["probability"], lg["probability"][:])
            a, b = lg["ellipse_semi_major_km"][:], lg["ellipse_semi_minor_km"][:]
            self.assertEqual(len(plot.data["ellipses"]), 3)
            for (k, x, y), ai, bi in zip(plot.data["ellipses"], a, b):
                r = np.hypot(x, y)
                self.assertAlmostEqual(r.max(), ai, places=6)
                self.assertAlmostEqual(r.min(), bi, delta=1e-3 * ai)
        self.assertGreater(plot.data["coastline_segments"], 0, "Svalbard coast drawn")
        self.assertIn("launch_xy_km", plot.data)
        self.assertGreater(plot.data["scale_km"], 0)
        ax = plot.figure.axes[0]
        self.assertIn("[km]", ax.get_xlabel())
        png = os.path.join(self.dir, "landing.png")
        r = run([SABAT_PLOT, "landing", self.h5, "-o", png])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(common.png_size(png), (1000, 900))

    def test_sensitivity(self):
        plot = eplot.plot_sensitivity(self.h5)
        with h5py.File(self.h5, "r") as f:
            rho = f["sensitivity/spearman"][:]
            np.testing.assert_array_equal(plot.data["spearman"], rho)
            self.assertEqual(plot.data["parameters"], ["gas.free_lift", "payload.mass_kg"])
        image = plot.figure.axes[0].get_images()[0].get_array()
        np.testing.assert_array_equal(np.ma.filled(image, np.nan), rho)
        pdf = os.path.join(self.dir, "sens.pdf")
        r = run([SABAT_PLOT, "sensitivity", self.h5, "-o", pdf])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertGreater(os.path.getsize(pdf), 1000)

    def test_flight_file_given_to_landing(self):
        fl = common.make_flight(self.dir)
        r = run([SABAT_PLOT, "landing", fl, "-o", os.path.join(self.dir, "x.png")])
        self.assertEqual(r.returncode, 2)
        self.assertIn("expected 'sabat-ensemble'", r.stderr)
        self.assertNotIn("Traceback", r.stderr)


if __name__ == "__main__":
    unittest.main()
