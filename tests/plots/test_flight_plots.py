"""sabat-plot flight / compare on a short real flight, and bad-input handling."""

import os
import unittest

import h5py
import numpy as np

import common
from common import SABAT_PLOT, run

from sabatplot import geo  # noqa: E402
from sabatplot import flight as fplot  # noqa: E402
from sabatplot import style  # noqa: E402


class FlightPlotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = common.tempdir()
        cls.dir = cls.tmp.name
        cls.h5 = common.make_flight(cls.dir, "per-axis")
        cls.h5_const = common.make_flight(cls.dir, "constant")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_flight_data_equal_hdf5(self):
        plot = fplot.plot_flight(self.h5)
        with h5py.File(self.h5, "r") as f:
            t = f["trajectory"]
            np.testing.assert_array_equal(plot.data["time_h"], t["time"][:] / 3600.0)
            np.testing.assert_array_equal(plot.data["altitude_km"], t["altitude"][:] / 1000.0)
            np.testing.assert_array_equal(plot.data["v_up_mps"], t["v_up"][:])
            np.testing.assert_array_equal(plot.data["gas_temperature_K"], t["gas_temperature"][:])
            np.testing.assert_array_equal(plot.data["ballast_kg"], t["ballast"][:])
            np.testing.assert_array_equal(plot.data["vented_gas_kg"], t["vented_gas"][:])
            kinds = [k.decode() if isinstance(k, bytes) else k for k in f["events/kind"][:]]
            self.assertEqual(plot.data["event_kind"], kinds)
            np.testing.assert_array_equal(plot.data["event_time_h"], f["events/time"][:] / 3600.0)
            alt_axis = plot.figure.axes[0]
            # The first line of the altitude panel is the altitude curve as drawn.
            x, y = alt_axis.get_lines()[0].get_data()
            np.testing.assert_allclose(x, t["time"][:] / 3600.0)
            np.testing.assert_allclose(y, t["altitude"][:] / 1000.0)
        # Every event has a marker on the altitude panel.
        markers = [ln for ln in alt_axis.get_lines() if ln.get_linestyle() == "None"]
        self.assertEqual(len(markers), len(kinds))
        self.assertIn("altitude [km]", alt_axis.get_ylabel())
        for ax in plot.figure.axes:
            if ax.get_lines():
                self.assertRegex(ax.get_ylabel(), r"\[.+\]", "every y label carries its unit")
        # The ground track: the trajectory's positions in km about the launch
        # site, coloured by altitude, over GSHHG land with a graticule.
        track = [a for a in plot.figure.axes if a.get_title().startswith("Ground track")][0]
        lc = [c for c in track.collections if c.get_gid() == "ground_track"][0]
        with h5py.File(self.h5, "r") as f:
            lat, lon = f["trajectory/latitude"][:], f["trajectory/longitude"][:]
            alt = f["trajectory/altitude"][:] / 1000.0
        x, y = geo.aeqd_forward(lat[0], lon[0], lat, lon)
        np.testing.assert_allclose(plot.data["track_east_km"], x)
        np.testing.assert_allclose(plot.data["track_north_km"], y)
        segs = lc.get_segments()
        self.assertEqual(len(segs), len(x) - 1)
        np.testing.assert_allclose(segs[-1][1], [x[-1], y[-1]])
        np.testing.assert_allclose(lc.get_array(), 0.5 * (alt[:-1] + alt[1:]))
        self.assertAlmostEqual(plot.data["track_end_distance_km"], np.hypot(x[-1], y[-1]))
        self.assertTrue(any(ln.get_gid() == "graticule" for ln in track.get_lines()))
        # Ny-Alesund is on land: the launch site's cell of the fill is land.
        self.assertGreater(plot.data["track_land_cells"], 0)
        self.assertTrue([c for c in track.collections if c.get_gid() == "land"])
        style.save(plot, os.path.join(self.dir, "direct.png"))

    def test_flight_cli_png_and_pdf(self):
        png = os.path.join(self.dir, "flight.png")
        r = run([SABAT_PLOT, "flight", self.h5, "-o", png])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertGreater(os.path.getsize(png), 20000)
        self.assertEqual(common.png_size(png), (1200, 1400))
        pdf = os.path.join(self.dir, "flight.pdf")
        r = run([SABAT_PLOT, "flight", self.h5, "-o", pdf])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(pdf, "rb") as f:
            self.assertEqual(f.read(5), b"%PDF-")

    def test_compare(self):
        plot = fplot.plot_compare([self.h5, self.h5_const])
        self.assertEqual(sorted(plot.data), ["drag: constant", "drag: per-axis"])
        with h5py.File(self.h5_const, "r") as f:
            d = plot.data["drag: constant"]
            np.testing.assert_array_equal(d["altitude_km"], f["trajectory/altitude"][:] / 1000.0)
            np.testing.assert_array_equal(d["v_up_mps"], f["trajectory/v_up"][:])
        ax = plot.figure.axes[0]
        self.assertEqual(len(ax.get_lines()), 2)
        self.assertEqual([t.get_text() for t in ax.get_legend().get_texts()],
                         ["drag: per-axis", "drag: constant"])
        colours = {ln.get_color() for ln in ax.get_lines()}
        self.assertTrue(colours <= set(style.CYCLE), "Okabe-Ito colours")
        png = os.path.join(self.dir, "compare.png")
        r = run([SABAT_PLOT, "compare", self.h5, self.h5_const, "-o", png, "--labels", "a,b"])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(common.png_size(png), (1000, 1000))


class BadInputTest(unittest.TestCase):
    """One clear message on stderr, exit code 2, no traceback."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = common.tempdir()
        cls.dir = cls.tmp.name
        cls.good = common.make_flight(cls.dir)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def check_fails(self, args, *fragments):
        r = run([SABAT_PLOT] + args + ["-o", os.path.join(self.dir, "x.png")])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertNotIn("Traceback", r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        for frag in fragments:
            self.assertIn(frag, r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "x.png")))

    def h5(self, name, build):
        path = os.path.join(self.dir, name)
        with h5py.File(path, "w") as f:
            build(f)
        return path

    def test_not_hdf5(self):
        path = os.path.join(self.dir, "text.h5")
        with open(path, "w") as f:
            f.write("not hdf5\n")
        self.check_fails(["flight", path], "not an HDF5 file", "sabat-flight")

    def test_missing_file(self):
        self.check_fails(["flight", os.path.join(self.dir, "nope.h5")], "no such file")

    def test_not_sabat(self):
        path = self.h5("other.h5", lambda f: f.create_dataset("x", data=[1.0]))
        self.check_fails(["flight", path], "not a sabat output", "file_type")

    def test_older_version(self):
        def build(f):
            f.attrs["file_type"] = "sabat-flight"
            f.attrs["format_version"] = np.int64(0)
        self.check_fails(["flight", self.h5("old.h5", build)], "format version 0", "older",
                         "versions 1, 2 and 3")

    def test_missing_group(self):
        path = os.path.join(self.dir, "nogroup.h5")
        import shutil
        shutil.copy(self.good, path)
        with h5py.File(path, "a") as f:
            del f["events"]
        self.check_fails(["flight", path], "no group '/events'")

    def test_wrong_type(self):
        self.check_fails(["bands", self.good], "file_type is 'sabat-flight'", "'sabat-ensemble'")

    def test_bad_extension(self):
        r = run([SABAT_PLOT, "flight", self.good, "-o", os.path.join(self.dir, "x.jpg")])
        self.assertEqual(r.returncode, 2)
        self.assertIn(".png or .pdf", r.stderr)
        self.assertNotIn("Traceback", r.stderr)


class GshhgLevelTest(unittest.TestCase):
    def test_land_and_sea_of_known_places(self):
        # The rule of sabat's land/sea test, in Python for the land fill:
        # inland Spitsbergen and Nordaustlandet's ice cap are land; the
        # Greenland Sea, Isfjorden and the Barents Sea are sea; at the
        # intermediate and low resolutions.
        places = [(78.50, 17.00, 1), (79.80, 23.00, 1), (78.20, 15.60, 1),
                  (76.00, 0.00, 0), (78.30, 14.50, 0), (75.00, 40.00, 0)]
        lat = np.array([p[0] for p in places])
        lon = np.array([p[1] for p in places])
        for res in ("i", "l"):
            path = os.path.join(geo.GSHHG_DIR, f"binned_GSHHS_{res}.nc")
            if not os.path.exists(path):
                self.skipTest(f"{path} not installed")
            levels = geo.gshhg_levels(path, lat, lon)
            self.assertEqual(list(levels % 2), [p[2] for p in places], res)


if __name__ == "__main__":
    unittest.main()
