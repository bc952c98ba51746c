"""sabat-plot bands / landing / sensitivity on a small real ensemble."""

import json
import os
import shutil
import unittest

import h5py
import numpy as np

import common
from common import SABAT_PLOT, run

from sabatplot import ensemble as eplot  # noqa: E402
from sabatplot import geo  # noqa: E402
from sabatplot.reader import SabatFileError  # noqa: E402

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


def check_map_elements(test, plot, ax, land_in_view=True):
    """The landing map's graticule, land fill and legend outside the map."""
    grat = plot.data["graticule"]
    test.assertGreaterEqual(len(grat["lat"]) + len(grat["lon"]), 3)
    test.assertTrue(any(ln.get_gid() == "graticule" for ln in ax.get_lines()))
    test.assertTrue(grat["labels"], "the graticule is labelled")
    for t in grat["labels"]:
        test.assertRegex(t.get_text(), r"°[NSEW]$")
    # Svalbard's land filled (on the overview when the view is all sea).
    if land_in_view:
        test.assertGreater(plot.data["land_cells"], 0)
    where = ax if land_in_view else plot.data["inset_axes"]
    land = [c for c in where.collections if c.get_gid() == "land"]
    test.assertTrue(land and land[0].get_paths(), "land patches drawn")
    # The legend (its own column) does not overlap the map.
    plot.figure.canvas.draw()
    renderer = plot.figure.canvas.get_renderer()
    legend_box = plot.data["legend"].get_window_extent(renderer)
    test.assertFalse(legend_box.overlaps(ax.get_window_extent(renderer)))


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
            for key, scale in (("altitude", 1000.0), ("v_up", 1.0)):
                # Format 3: the bands are those over every kept member.
                pm = ts[f"{key}_all_percentiles"][:]
                for p in (5, 16, 84, 95):
                    np.testing.assert_array_equal(plot.data[f"{key}_p{p:02d}"],
                                                  pm[:, pct.index(float(p))] / scale)
                self.assertEqual(plot.data[f"{key}_centre_name"], "median")
                np.testing.assert_array_equal(plot.data[f"{key}_centre"],
                                              pm[:, pct.index(50.0)] / scale)
            n_kept = int(f.attrs["n_kept"])
            kept = f["members/kept"][:] > 0
            kept_rows = np.flatnonzero(kept)[:20]
            np.testing.assert_array_equal(plot.data["track_altitude_km"],
                                          f["tracks/altitude_m"][:][kept_rows] / 1000.0)
            highest_km = np.nanmax(f["members/ceiling_m"][:][kept]) / 1000.0
            n_aloft = ts["n_aloft"][:]
        # What is on the axes: the median line and the band polygons.
        ax = plot.figure.axes[0]
        centre = [ln for ln in ax.get_lines() if ln.get_gid() == "altitude_centre"][0]
        np.testing.assert_allclose(centre.get_ydata(), plot.data["altitude_centre"])
        finite = np.isfinite(plot.data["altitude_p95"])
        for gid, hi in (("altitude_p05_p95", "altitude_p95"), ("altitude_p16_p84", "altitude_p84")):
            band = [c for c in ax.collections if c.get_gid() == gid][0]
            verts = band.get_paths()[0].vertices
            self.assertAlmostEqual(np.nanmax(verts[:, 1]), np.max(plot.data[hi][finite]))
        # No band, line or track above the highest altitude any member
        # reached (the mean + 1 sigma over the members still aloft did exceed
        # it after a cut-down); 1 mm of rounding in the ceiling's time.
        drawn_top = max(np.nanmax(c.get_paths()[0].vertices[:, 1]) for c in ax.collections
                        if c.get_gid() and c.get_gid().startswith("altitude_"))
        drawn_top = max(drawn_top, max(np.nanmax(ln.get_ydata()) for ln in ax.get_lines()
                                       if ln.get_gid() in ("altitude_centre", "member_track")))
        self.assertLessEqual(drawn_top, highest_km + 1e-6)
        self.assertAlmostEqual(plot.data["max_ceiling_m"] / 1000.0, highest_km)
        # The members aloft: a panel, the shading where fewer than all are
        # aloft, the phases labelled (the members are cut down at 1.5 h).
        np.testing.assert_array_equal(plot.data["n_aloft"], n_aloft)
        ax_n = plot.figure.axes[2]
        step = [ln for ln in ax_n.get_lines() if ln.get_gid() == "n_aloft"][0]
        np.testing.assert_array_equal(step.get_ydata(), n_aloft)
        first_down = plot.data["time_h"][np.flatnonzero(n_aloft < n_aloft.max())[0]]
        self.assertAlmostEqual(plot.data["fewer_aloft_from_h"], first_down)
        self.assertTrue(any(p.get_gid() == "fewer_aloft" for p in ax.patches))
        self.assertGreater(plot.data["descent_from_h"], 1.4)
        self.assertLess(plot.data["descent_from_h"], 1.7)
        phases = [t.get_text() for t in ax.texts if t.get_gid() == "phase_label"]
        self.assertEqual(phases, ["ascent and float", "descent"])
        self.assertIn(f"{n_kept} of", plot.figure._suptitle.get_text())
        png = os.path.join(self.dir, "bands.png")
        r = run([SABAT_PLOT, "bands", self.h5, "-o", png])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(common.png_size(png), (1100, 1000))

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
        check_map_elements(self, plot, ax)
        png = os.path.join(self.dir, "landing.png")
        r = run([SABAT_PLOT, "landing", self.h5, "-o", png])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(common.png_size(png), (1200, 900))

    def test_landing_map_zooms_on_the_cluster_with_an_inset(self):
        # The landings moved 600 km east of the launch (the tracks with
        # them): the map fits the cluster, an inset shows the whole flight.
        far = os.path.join(self.dir, "far.h5")
        shutil.copy(self.h5, far)
        with h5py.File(far, "r+") as f:
            lat0, lon0 = float(f["landing/mean_lat_deg"][()]), float(f["landing/mean_lon_deg"][()])
            lat_new, lon_new = geo.aeqd_inverse(lat0, lon0, 600.0, 0.0)
            f["landing/mean_lat_deg"][()] = lat_new
            f["landing/mean_lon_deg"][()] = lon_new
        plot = eplot.plot_landing(far)
        self.assertTrue(plot.data["inset"])
        ax = plot.figure.axes[0]
        cx, cy, half = plot.data["view"]
        east, north = plot.data["east_km"], plot.data["north_km"]
        self.assertTrue(np.all(np.abs(east - cx) < half) and np.all(np.abs(north - cy) < half))
        lx, ly = plot.data["launch_xy_km"]
        self.assertGreater(max(abs(lx - cx), abs(ly - cy)), half, "the launch is off the zoom")
        ins = plot.data["inset_axes"]
        x0, x1 = ins.get_xlim()
        self.assertTrue(x0 < lx < x1, "the inset shows the launch site")
        frame = [p for p in ins.patches if p.get_gid() == "view_frame"][0]
        self.assertAlmostEqual(frame.get_width(), 2 * half)
        # The inset is beside the map, not over it.
        plot.figure.canvas.draw()
        renderer = plot.figure.canvas.get_renderer()
        self.assertFalse(ins.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer)))
        check_map_elements(self, plot, ax, land_in_view=False)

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

    def test_sobol_sensitivity(self):
        """`sabat ensemble --sensitivity 8`: /sensitivity/sobol, the JSON and the bar plot."""
        toml = os.path.join(self.dir, "ens.toml")
        h5 = os.path.join(self.dir, "sobol.h5")
        js = os.path.join(self.dir, "sobol.json")
        r = run([common.sabat_binary(), "ensemble", toml, "--sensitivity", "8", "-o", h5,
                 "--summary-json", js, "--threads", "2"])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("Sobol' sensitivity: 8 base points x (k = 3 factors + 2) = 40 flights", r.stdout)
        with open(js) as f:
            sj = json.load(f)["sensitivity"]
        self.assertEqual(sj["factors"], ["weather", "gas.free_lift", "payload.mass_kg"])
        with h5py.File(h5, "r") as f:
            g = f["sensitivity/sobol"]
            self.assertEqual(int(g.attrs["base_points"]), 8)
            self.assertEqual(int(g.attrs["flights"]), 40)
            self.assertEqual(f["members/id"].shape[0], 40)
            self.assertIn("Jansen", g.attrs["estimator_total"].decode()
                          if isinstance(g.attrs["estimator_total"], bytes) else g.attrs["estimator_total"])
            outputs = [o.decode() if isinstance(o, bytes) else o for o in g["outputs"][:]]
            s1, st = g["S1"][:], g["ST"][:]
            self.assertEqual(s1.shape, (3, len(outputs)))
            o = outputs.index("landing_distance_km")
            self.assertAlmostEqual(sj["outputs"]["landing_distance_km"]["factors"]["weather"]["ST"],
                                   st[0, o])
        plot = eplot.plot_sobol(h5)
        np.testing.assert_array_equal(plot.data["S1"], s1)
        np.testing.assert_array_equal(plot.data["ST"], st)
        # One panel per output, two bar groups (S1, ST) of 3 factors each.
        panels = [ax for ax in plot.figure.axes if ax.get_visible()]
        self.assertEqual(len(panels), len(outputs))
        widths = [p.get_width() for p in panels[o].patches]
        np.testing.assert_allclose(widths, np.concatenate([s1[:, o], st[:, o]]))
        png = os.path.join(self.dir, "sobol.png")
        r = run([SABAT_PLOT, "sensitivity", h5, "-o", png])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertGreater(os.path.getsize(png), 10000)
        # --spearman: the rank-correlation heat map of the same file.
        r = run([SABAT_PLOT, "sensitivity", h5, "--spearman", "-o", os.path.join(self.dir, "sp.png")])
        self.assertEqual(r.returncode, 0, r.stderr)
        with self.assertRaises(SabatFileError):
            eplot.plot_sobol(self.h5)

    def test_flight_file_given_to_landing(self):
        fl = common.make_flight(self.dir)
        r = run([SABAT_PLOT, "landing", fl, "-o", os.path.join(self.dir, "x.png")])
        self.assertEqual(r.returncode, 2)
        self.assertIn("expected 'sabat-ensemble'", r.stderr)
        self.assertNotIn("Traceback", r.stderr)


if __name__ == "__main__":
    unittest.main()
