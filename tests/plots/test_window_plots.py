"""sabat-plot window on a small real launch window (6 candidates, 4 members)."""

import os
import time
import unittest

import h5py
import numpy as np

import common
from common import SABAT_PLOT, run

from sabatplot import window as wplot  # noqa: E402

#: Six days around the go days of the 2019 study; 4 members; no forbidden zone
#: (one risk not applicable). ~1 s on 2 threads.
WINDOW_TOML = """\
name = "test window"
members = 4
seed = 7
flight = "{ensembles}/isa-per-axis.toml"

[soundings]
glob = "{soundings}/ID_01004_2019*"
hours = [12]

[statistics]
grid_step_s = 120.0

[candidates]
from = "2019-01-30T12:00:00Z"
to = "2019-02-04T12:00:00Z"

[mission]
min_float_altitude_m = 30000.0
min_float_duration_s = 1800.0
flight_time_s = 36000.0
descent_allowance_s = 7200.0
recovery_area = "{ensembles}/svalbard-recovery.geojson"
max_landing_distance_km = 400.0

[mission.thresholds]
at_sea = 0.6
outside_recovery = 0.6
float_too_short = 0.5

[[uncertain]]
name = "gas.free_lift"
distribution = "uniform"
min = 0.15
max = 0.25
"""


def make_window(folder):
    """Runs `sabat window` on the small window; returns the .h5 path."""
    toml = os.path.join(folder, "win.toml")
    with open(toml, "w") as f:
        f.write(WINDOW_TOML.format(ensembles=os.path.join(common.SOURCE, "ensembles"),
                                   soundings=os.path.join(common.SOURCE, "soundings", "ny-alesund")))
    out = os.path.join(folder, "win.h5")
    r = run([common.sabat_binary(), "window", toml, "-o", out, "--quiet", "--threads", "2"])
    if r.returncode != 0 or not os.path.exists(out):
        raise RuntimeError(f"sabat window failed ({r.returncode}): {r.stderr}")
    return out


class WindowPlotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = common.tempdir()
        cls.dir = cls.tmp.name
        cls.h5 = make_window(cls.dir)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_plotted_table_equals_hdf5(self):
        plot = wplot.plot_window(self.h5)
        d = plot.data
        with h5py.File(self.h5, "r") as f:
            r, m = f["risks"], f["mission"]
            t = r["launch_time_unix"][:]
            order = np.argsort(t, kind="stable")
            n = len(t)
            self.assertEqual(n, 6)
            names = [s.decode() for s in m["risk_names"][:]]
            applicable = m["applicable"][:].astype(bool)
            self.assertEqual(d["risk_names"], names)
            self.assertFalse(applicable[names.index("forbidden_zone")])
            np.testing.assert_array_equal(d["applicable"], applicable)
            np.testing.assert_array_equal(d["threshold"], m["threshold"][:])
            np.testing.assert_array_equal(d["launch_time_unix"], t[order])
            self.assertTrue(np.all(np.diff(d["launch_time_unix"]) > 0), "time order")
            self.assertEqual(d["launch_time"], [r["launch_time"][k].decode() for k in order])
            np.testing.assert_array_equal(d["go"], r["go"][:][order].astype(bool))
            self.assertEqual(d["deciding_risk"], [r["deciding_risk"][k].decode() for k in order])
            for i, name in enumerate(names):
                for key, suffix in (("probability", ""), ("p_lo", "_lo"), ("p_hi", "_hi")):
                    if applicable[i]:
                        np.testing.assert_array_equal(d[key][i], r[f"p_{name}{suffix}"][:][order])
                    else:
                        self.assertTrue(np.all(np.isnan(d[key][i])), f"{name} not applicable")
            np.testing.assert_array_equal(d["float_altitude_km"],
                                          r["float_altitude_mean_m"][:][order] / 1000.0)
            np.testing.assert_array_equal(d["float_duration_h"],
                                          r["float_duration_mean_s"][:][order] / 3600.0)
            members = int(f.attrs["members_per_candidate"])
            go = r["go"][:][order].astype(bool)
            deciding = [r["deciding_risk"][k].decode() for k in order]
        self.assertEqual(d["layout"], "heatmap")
        self.assertTrue(go.any() and not go.all(), "the window has go and no-go candidates")
        # What is on the axes: the heat map image, the go row, the deciding frames.
        ax_go, ax = plot.figure.axes[0], plot.figure.axes[1]
        image = [im for im in ax.get_images() if im.get_gid() == "risk_heatmap"][0]
        np.testing.assert_array_equal(np.ma.filled(image.get_array(), np.nan), d["probability"])
        self.assertEqual(image.get_clim(), (0.0, 1.0))
        go_row = [im for im in ax_go.get_images() if im.get_gid() == "go_row"][0]
        np.testing.assert_array_equal(np.asarray(go_row.get_array())[0], go.astype(float))
        # A candidate whose risks are all 0 has deciding risk "none": no frame.
        framed = [(j, names.index(k)) for j, k in enumerate(deciding) if k != "none"]
        self.assertEqual(d["deciding_cells"], framed)
        frames = [p for p in ax.patches if p.get_gid() == "deciding"]
        self.assertEqual(len(frames), len(framed))
        for p, (j, i) in zip(frames, d["deciding_cells"]):
            self.assertAlmostEqual(p.get_x() + p.get_width() / 2, j)
            self.assertAlmostEqual(p.get_y() + p.get_height() / 2, i)
        ax_fl = plot.figure.axes[2]
        alt = [ln for ln in ax_fl.get_lines() if ln.get_gid() == "float_altitude"][0]
        np.testing.assert_array_equal(alt.get_ydata(), d["float_altitude_km"])
        self.assertIn("UTC", ax_fl.get_xlabel())
        self.assertEqual([t.get_text() for t in ax_fl.get_xticklabels()],
                         [s[:10] for s in d["launch_time"]])
        title = plot.figure._suptitle.get_text()
        self.assertIn("win.h5", title)
        self.assertIn(f"{members} members", title)
        self.assertIn(f"{int(go.sum())} go", title)
        png = os.path.join(self.dir, "window.png")
        r = run([SABAT_PLOT, "window", self.h5, "-o", png])
        self.assertEqual(r.returncode, 0, r.stderr)
        w, h = common.png_size(png)
        self.assertGreaterEqual(w, 800)
        self.assertGreaterEqual(h, 600)
        self.assertGreater(os.path.getsize(png), 20000)

    def test_many_candidates_on_a_time_axis(self):
        # The same table repeated 70 times over consecutive days (420 candidates,
        # with a gap), as in a year study: a date-axis heat map.
        big = os.path.join(self.dir, "big.h5")
        with h5py.File(self.h5, "r") as src, h5py.File(big, "w") as dst:
            for k, v in src.attrs.items():
                dst.attrs[k] = v
            src.copy("mission", dst)
            r = src["risks"]
            n0 = len(r["launch_time_unix"])
            reps = 70
            t = r["launch_time_unix"][0] + 86400.0 * np.arange(n0 * reps)
            t[n0 * reps // 2:] += 30 * 86400.0  # a month without soundings
            g = dst.create_group("risks")
            for k in r:
                v = np.tile(r[k][:], reps)
                g.create_dataset(k, data=t if k == "launch_time_unix" else v)
        plot = wplot.plot_window(big)
        d = plot.data
        self.assertEqual(d["layout"], "timeline")
        self.assertEqual(len(d["go"]), n0 * reps)
        ax = plot.figure.axes[1]
        mesh = [c for c in ax.collections if c.get_gid() == "risk_heatmap"][0]
        cols = d["mesh_columns"]
        self.assertEqual(int(np.sum(cols < 0)), 1, "one gap column")
        drawn = np.ma.filled(mesh.get_array(), np.nan).reshape(len(d["risk_names"]), len(cols))
        np.testing.assert_array_equal(drawn[:, cols >= 0], d["probability"][:, cols[cols >= 0]])
        self.assertTrue(np.all(np.isnan(drawn[:, cols < 0])))
        png = os.path.join(self.dir, "big.png")
        r = run([SABAT_PLOT, "window", big, "-o", png])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(common.png_size(png)[0], 1500)

    def test_go_day_labels_do_not_overlap(self):
        # 300 daily candidates of which 9 close together are go (as the
        # 2019 study's January-February go days): each is named once, and
        # no two labels overlap on the drawn figure.
        many = os.path.join(self.dir, "go-days.h5")
        go_days = [20, 21, 23, 24, 25, 27, 30, 31, 150]
        with h5py.File(self.h5, "r") as src, h5py.File(many, "w") as dst:
            for k, v in src.attrs.items():
                dst.attrs[k] = v
            src.copy("mission", dst)
            r = src["risks"]
            n0 = len(r["launch_time_unix"])
            reps = 50
            t = r["launch_time_unix"][0] + 86400.0 * np.arange(n0 * reps)
            g = dst.create_group("risks")
            for k in r:
                if k == "launch_time_unix":
                    g.create_dataset(k, data=t)
                elif k == "launch_time":
                    iso = [time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(s)) for s in t]
                    g.create_dataset(k, data=np.array(iso, dtype="S"))
                elif k == "go":
                    go = np.zeros(n0 * reps, dtype=r[k].dtype)
                    go[go_days] = 1
                    g.create_dataset(k, data=go)
                else:
                    g.create_dataset(k, data=np.tile(r[k][:], reps))
        plot = wplot.plot_window(many)
        self.assertEqual(plot.data["layout"], "timeline")
        labels = plot.data["go_labels"]
        expected = [time.strftime("%Y-%m-%d", time.gmtime(t[j])) for j in go_days]
        self.assertEqual([a.get_text() for a in labels], expected)
        plot.figure.canvas.draw()
        renderer = plot.figure.canvas.get_renderer()
        boxes = [a.get_window_extent(renderer) for a in labels]
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                self.assertFalse(boxes[i].overlaps(boxes[j]),
                                 f"labels {expected[i]} and {expected[j]} overlap")
        # Every label is inside the figure (none pushed off its top).
        fig_box = plot.figure.bbox
        for b in boxes:
            self.assertTrue(fig_box.y1 >= b.y1 and b.y0 >= fig_box.y0)

    def test_ensemble_file_given_to_window(self):
        from test_ensemble_plots import make_ensemble
        ens = make_ensemble(self.dir)
        r = run([SABAT_PLOT, "window", ens, "-o", os.path.join(self.dir, "x.png")])
        self.assertEqual(r.returncode, 2)
        self.assertIn("expected 'sabat-window'", r.stderr)
        self.assertIn("sabat-plot bands", r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertNotIn("Traceback", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "x.png")))
        # And a window file given to an ensemble command names `window`.
        r = run([SABAT_PLOT, "bands", self.h5, "-o", os.path.join(self.dir, "y.png")])
        self.assertEqual(r.returncode, 2)
        self.assertIn("'sabat-plot window'", r.stderr)

    def test_old_format_and_missing_group(self):
        for what in ("old", "nogroup"):
            bad = os.path.join(self.dir, f"{what}.h5")
            with h5py.File(bad, "w") as f:
                f.attrs["file_type"] = "sabat-window"
                f.attrs["format_version"] = 0 if what == "old" else 1
                if what == "nogroup":
                    f.create_group("mission")
            r = run([SABAT_PLOT, "window", bad, "-o", os.path.join(self.dir, "z.png")])
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn("older format" if what == "old" else "no group '/risks'", r.stderr)
            self.assertNotIn("Traceback", r.stderr)


if __name__ == "__main__":
    unittest.main()
