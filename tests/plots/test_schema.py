"""The output schema (docs/output-*.md) seen with the ecosystem's tools.

Every group of every file kind opens in xarray with the h5netcdf engine,
with named dimensions of the right sizes and CF units and long_name on every
variable; values read that way equal the C++ results printed elsewhere (the
summary JSON, the window CSV); the same run gives the same bytes; a full disk
during the write gives exit 1, a clear message, no partial file and the old
file intact; sabat-plot still reads the files of format version 1
(tests/data/format-v1/).
"""

import csv
import glob
import json
import os
import subprocess
import unittest

import h5py
import matplotlib
import numpy as np
import xarray as xr

matplotlib.use("Agg")

import common
from common import SABAT_PLOT, run

import test_ensemble_plots
import test_window_plots

from sabatplot import reader  # noqa: E402
from sabatplot import ensemble as eplot  # noqa: E402

OLD = os.path.join(common.SOURCE, "tests", "data", "format-v1")

#: Member fields written since the format-1 test files were made (the
#: readers take the list of fields from the file, so a file without them
#: reads as before).
ADDED_IN_FORMAT_2 = (
    "max_below_data_bottom_m",
    "weather_cycle_unix_s",
    "weather_member",
    "launch_cd",
    "launch_ascent_speed_mps",
    "drag_floor_time_s",
    "landing_gshhg_level",
    "rejected",
    "rhs_evaluations",
    # within format 3: the launch against the model terrain, leaving the grid
    "launch_below_terrain_m",
    "outside_grid_s",
    "left_grid_s",
)


def open_group(path, group):
    return xr.open_dataset(path, group=group, engine="h5netcdf")


def units_of(var):
    """CF units of a variable (xarray moves the units of decoded times to encoding)."""
    return var.attrs.get("units", var.encoding.get("units"))


class SchemaTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = common.tempdir()
        cls.dir = cls.tmp.name
        cls.flight = common.make_flight(cls.dir)
        cls.ensemble = test_ensemble_plots.make_ensemble(cls.dir)
        cls.window = test_window_plots.make_window(cls.dir)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def check_cf(self, ds, where):
        """Every variable has a units and a long_name attribute."""
        self.assertGreater(len(ds.variables), 0, where)
        for name, var in ds.variables.items():
            if name in ds.dims and "long_name" not in var.attrs:
                continue  # a bare dimension (no coordinate values)
            self.assertIsNotNone(units_of(var), f"{where}/{name} has no units")
            self.assertIn("long_name", var.attrs, f"{where}/{name} has no long_name")

    # ----------------------------------------------------------------- flight
    def test_flight_groups(self):
        with open_group(self.flight, "trajectory") as ds:
            self.check_cf(ds, "trajectory")
            n = ds.sizes["time"]
            self.assertEqual(n, 121)  # 1 h every 30 s, plus t = 0
            self.assertIn("time", ds.coords)  # the time dataset is the coordinate variable
            self.assertEqual(ds["altitude"].dims, ("time",))
            self.assertEqual(ds["altitude"].attrs["units"], "m")
            self.assertEqual(ds["latitude"].attrs["units"], "degrees_north")
            # CF time since the launch: xarray decodes it to dates.
            self.assertEqual(units_of(ds["time"]), "seconds since 2020-06-21T12:00:00Z")
            self.assertEqual(ds["time"].values[0], np.datetime64("2020-06-21T12:00:00"))
            self.assertEqual(ds["time"].values[1], np.datetime64("2020-06-21T12:00:30"))
            self.assertEqual(ds["time"].attrs["standard_name"], "time")
            self.assertEqual(ds["latitude"].attrs["standard_name"], "latitude")
            self.assertEqual(ds["longitude"].attrs["standard_name"], "longitude")
            self.assertEqual(ds["altitude"].attrs["standard_name"],
                             "height_above_reference_ellipsoid")
            # .plot() draws against time.
            line = ds.altitude.plot()[0]
            self.assertEqual(line.axes.get_xlabel().split(" ")[0], "time")
            # The launch-site elevation, through the geodetic round trip (1 um).
            self.assertAlmostEqual(float(ds["altitude"][0]), 15.5, delta=1e-6)
        with open_group(self.flight, "events") as ds:
            self.check_cf(ds, "events")
            self.assertEqual(ds["kind"].dims, ("event",))
            self.assertEqual(str(ds["kind"].values[0]), "launch")
        with open_group(self.flight, "launch_site") as ds:
            self.check_cf(ds, "launch_site")
            self.assertEqual(float(ds["latitude_deg"]), 78.925)
            self.assertEqual(float(ds["longitude_deg"]), 11.922)
            self.assertEqual(float(ds["elevation_m"]), 15.5)
            self.assertEqual(ds["time_unix"].values, np.datetime64("2020-06-21T12:00:00"))
        # The summary against the C++ summary JSON of the same flight.
        js = os.path.join(self.dir, "flight.json")
        toml = os.path.join(self.dir, "flight-per-axis.toml")
        r = run([common.sabat_binary(), "fly", toml, "-o", os.path.join(self.dir, "again.h5"),
                 "--summary-json", js, "-q"])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(js) as f:
            summary = json.load(f)
        with open_group(self.flight, "summary") as ds:
            self.check_cf(ds, "summary")
            self.assertEqual(float(ds["max_ascent_speed"]), summary["max_ascent_speed_mps"])
            self.assertEqual(float(ds["ceiling"]), summary["ceiling_m"])
        with xr.open_dataset(self.flight, engine="h5netcdf") as root:
            self.assertEqual(root.attrs["format_version"], 3)
            self.assertEqual(root.attrs["Conventions"], "CF-1.10")
            self.assertIn("[launch]", root.attrs["config_toml"])

    # --------------------------------------------------------------- ensemble
    def test_ensemble_groups(self):
        js = os.path.join(self.dir, "ens.json")
        r = run([common.sabat_binary(), "ensemble", os.path.join(self.dir, "ens.toml"),
                 "-o", os.path.join(self.dir, "ens-1thread.h5"), "--summary-json", js, "--quiet",
                 "--threads", "1"])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(js) as f:
            summary = json.load(f)
        n = summary["n_members"]
        with open_group(self.ensemble, "members") as ds:
            self.check_cf(ds, "members")
            self.assertEqual(ds.sizes["member"], n)
            self.assertEqual(ds.sizes["parameter"], 2)
            self.assertEqual(ds["sampled"].dims, ("member", "parameter"))
            self.assertEqual(ds["float_altitude_m"].attrs["units"], "m")
            self.assertEqual(str(ds["launch_time_unix"].dtype), "datetime64[ns]")
            kept = ds["kept"].values > 0
            vmax = ds["max_ascent_speed_mps"].values[kept]
            want = summary["max_ascent_speed_mps"]["mean"]
            # The mean of the member values equals the C++ statistic up to the
            # summation order (numpy's pairwise sum): 1e-12 relative.
            self.assertGreater(want, 1.0)
            self.assertAlmostEqual(np.nanmean(vmax), want, delta=1e-12 * want)
            # The field table is in the file: the reader takes it from there.
            fields = list(ds.attrs["fields"])
            # The member ids are the coordinate of `member`.
            np.testing.assert_array_equal(ds["member"].values, ds["id"].values)
            self.assertIn("float_altitude_m", fields)
            self.assertEqual(len(fields), len(ds.attrs["field_units"]))
        with reader.SabatFile(self.ensemble, "sabat-ensemble") as f:
            table = f.member_fields()
            self.assertEqual(table["landing_distance_km"]["units"], "km")
            self.assertEqual(list(table), fields)
            self.assertEqual(f.launch_site(), (78.925, 11.922, 15.5))
        with open_group(self.ensemble, "timeseries") as ds:
            self.check_cf(ds, "timeseries")
            self.assertEqual(ds.sizes["time"], 181)  # 3 h every 60 s, plus t = 0
            self.assertEqual(ds.sizes["percentile"], 5)
            self.assertEqual(ds["altitude_percentiles"].dims, ("time", "percentile"))
            self.assertEqual(float(ds["altitude_mean"][0]), 15.5)  # all on the launch site
            # Coordinate variables: time [s since launch] and percentile [%].
            self.assertEqual(set(ds.coords), {"time", "percentile"})
            self.assertEqual(ds["time"].attrs["units"], "s")
            self.assertEqual(float(ds["time"][1]), 60.0)
            np.testing.assert_array_equal(ds["time"].values, ds["t_s"].values)
            np.testing.assert_array_equal(ds["percentile"].values, [5, 16, 50, 84, 95])
            self.assertEqual(ds["percentile"].attrs["units"], "%")
            line = ds.altitude_mean.plot()[0]
            self.assertEqual(line.axes.get_xlabel().split(" ")[0], "time")
            np.testing.assert_array_equal(line.get_xdata(), ds["t_s"].values)
            self.assertEqual(float(ds.altitude_all_percentiles.sel(percentile=50)[0]), 15.5)
            # The statistics over all members (landed ones held on the ground):
            # every member counts at every time, the band lies within the members.
            self.assertTrue((ds["n_all"].values == summary["n_kept"]).all())
            self.assertTrue((ds["n_aloft"].values <= ds["n_all"].values).all())
            top = ds.altitude_all_percentiles.sel(percentile=95)
            self.assertTrue((top <= ds.altitude_all_max).all())
            self.assertTrue((ds.altitude_all_percentiles.sel(percentile=5)
                             >= ds.altitude_all_min).all())
            self.assertEqual(ds["altitude_all_mean"].attrs["standard_name"],
                             "height_above_reference_ellipsoid")
        with open_group(self.ensemble, "landing") as ds:
            self.check_cf(ds, "landing")
            self.assertEqual(ds["covariance_km2"].shape, (2, 2))
            self.assertEqual(int(ds["n"]), ds.sizes["landing"])
            self.assertEqual(ds["probability"].dims, ("grid_north", "grid_east"))
            self.assertAlmostEqual(float(ds["probability"].sum()), 1.0, places=12)
            np.testing.assert_array_equal(ds["ellipse"].values, [1.0, 2.0, 3.0])
            edges = ds["grid_east_edges_km"].values
            np.testing.assert_allclose(ds["grid_east"].values, 0.5 * (edges[1:] + edges[:-1]))
        with open_group(self.ensemble, "sensitivity") as ds:
            self.check_cf(ds, "sensitivity")
            self.assertEqual(ds["spearman"].dims, ("parameter", "output"))
            self.assertEqual(list(ds["parameters"].values), ["gas.free_lift", "payload.mass_kg"])
        with open_group(self.ensemble, "soundings") as ds:
            self.check_cf(ds, "soundings")
            self.assertEqual(ds["file"].dims, ("date",))
            self.assertGreater(ds.sizes["date"], 0)
        with open_group(self.ensemble, "tracks") as ds:
            self.check_cf(ds, "tracks")
            self.assertEqual(ds["altitude_m"].dims, ("member", "time"))
            self.assertEqual(ds.sizes["member"], n)
        with open_group(self.ensemble, "distributions/max_ascent_speed_mps") as ds:
            self.check_cf(ds, "distributions/max_ascent_speed_mps")
            self.assertEqual(ds["mean"].attrs["units"], "m/s")
            self.assertEqual(float(ds["mean"]), summary["max_ascent_speed_mps"]["mean"])
            self.assertEqual(float(ds["percentiles"][2]), summary["max_ascent_speed_mps"]["p50"])
            self.assertEqual(float(ds["percentiles"].sel(percentile=50)),
                             summary["max_ascent_speed_mps"]["p50"])
        with open_group(self.ensemble, "launch_site") as ds:
            self.assertEqual(float(ds["latitude_deg"]), 78.925)

    # ----------------------------------------------------------------- window
    def test_window_groups(self):
        out_csv = os.path.join(self.dir, "win.csv")
        r = run([common.sabat_binary(), "window", os.path.join(self.dir, "win.toml"),
                 "-o", os.path.join(self.dir, "win-1thread.h5"), "--csv", out_csv, "--quiet",
                 "--threads", "1"])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out_csv) as f:
            rows = {row["launch_time"]: row for row in csv.DictReader(f)}
        with xr.open_dataset(self.window, engine="h5netcdf") as ds:
            self.check_cf(ds, "/")
            self.assertEqual(ds["time_s"].dims, ("time",))
            self.assertIn("[mission]", ds.attrs["config_toml"])
        with open_group(self.window, "mission") as ds:
            self.check_cf(ds, "mission")
            self.assertEqual(ds.sizes["risk"], 6)
        with open_group(self.window, "risks") as ds:
            self.check_cf(ds, "risks")
            self.assertEqual(ds.sizes["candidate"], 6)
            self.assertEqual(len(rows), 6)
            for i in range(6):
                row = rows[str(ds["launch_time"].values[i])]
                self.assertEqual(int(ds["members"][i]), int(row["members"]))
                # The CSV prints 6 significant digits.
                self.assertAlmostEqual(float(ds["p_at_sea"][i]), float(row["p_at_sea"]),
                                       delta=1e-6)
        # Format 3: one group per kind of data, along the dimension `candidate`.
        with h5py.File(self.window, "r") as f:
            self.assertNotIn("candidates", f)
        with open_group(self.window, "risks") as risks:
            launch = risks["launch_time_unix"].values
            np.testing.assert_array_equal(risks["candidate"].values, np.arange(6))
        for g in ("timeseries", "scalars", "landing", "members"):
            with open_group(self.window, g) as ds:
                self.check_cf(ds, g)
                self.assertEqual(ds.sizes["candidate"], 6, g)
                np.testing.assert_array_equal(ds["candidate"].values, np.arange(6))
        with open_group(self.window, "members") as ds:
            self.assertEqual(ds.sizes["member"], 4)
            self.assertEqual(ds["fails"].dims, ("candidate", "member", "risk"))
            self.assertEqual(ds["float_altitude_m"].dims, ("candidate", "member"))
            self.assertEqual(ds["status"].dims, ("candidate", "member"))
            self.assertIn("float_altitude_m", ds.attrs["fields"])
            np.testing.assert_array_equal(ds["member"].values, ds["id"].values[0])
            # A member fails a risk where the risk table counts it.
            with open_group(self.window, "risks") as risks:
                k_sea = risks["k_at_sea"].values
            self.assertEqual(ds.sizes["risk"], 6)
            with open_group(self.window, "mission") as mission:
                names = [str(n) for n in mission["risk_names"].values]
            np.testing.assert_array_equal(
                ds["fails"].isel(risk=names.index("at_sea")).sum("member").values, k_sea)
        with open_group(self.window, "landing") as ds:
            self.assertEqual(ds["covariance_km2"].dims, ("candidate", "axis", "axis2"))
            self.assertEqual(ds["launch_time_unix"].values.tolist(), launch.tolist())
            for i in range(6):
                row = rows[str(np.datetime_as_string(launch[i], unit="s")) + "Z"]
                if row["landing_cep50_km"]:
                    self.assertAlmostEqual(float(ds["cep50_km"][i]), float(row["landing_cep50_km"]),
                                           delta=1e-5 * float(row["landing_cep50_km"]))
        with open_group(self.window, "timeseries") as ds:
            self.assertEqual(ds["altitude_percentiles"].dims, ("candidate", "time", "percentile"))
            self.assertEqual(ds["altitude_mean"].dims, ("candidate", "time"))
            self.assertEqual(ds["time"].attrs["units"], "s")
            # One candidate's band against time.
            line = ds.altitude_all_mean.isel(candidate=0).plot()[0]
            self.assertEqual(line.axes.get_xlabel().split(" ")[0], "time")
            self.assertTrue((ds.altitude_all_percentiles.sel(percentile=95)
                             <= ds.altitude_all_max).all())

    # ------------------------------------------------------- same run, same bytes
    def test_same_run_same_bytes(self):
        for kind, inp, first in (("fly", "flight-per-axis.toml", self.flight),
                                 ("ensemble", "ens.toml", self.ensemble),
                                 ("window", "win.toml", self.window)):
            again = os.path.join(self.dir, f"again-{kind}.h5")
            args = [common.sabat_binary(), kind, os.path.join(self.dir, inp), "-o", again]
            args += ["-q"] if kind == "fly" else ["--quiet", "--threads", "2"]
            r = run(args)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(first, "rb") as a, open(again, "rb") as b:
                self.assertTrue(a.read() == b.read(), f"{kind}: two runs differ in their bytes")

    # ------------------------------------------------------------ full disk
    def test_full_disk_keeps_the_old_file(self):
        """The write fails with EFBIG under a file-size limit (SIGXFSZ ignored):
        exit 1, a message naming the file and the reason, no partial file, the
        old file unchanged. 16 KiB is below every file kind's size (>= 40 KB)."""
        for kind, inp, extra in (("fly", "flight-per-axis.toml", ["-q"]),
                                 ("ensemble", "ens.toml", ["--quiet", "--threads", "2"]),
                                 ("window", "win.toml", ["--quiet", "--threads", "2"])):
            folder = os.path.join(self.dir, f"full-{kind}")
            os.makedirs(folder, exist_ok=True)
            out = os.path.join(folder, "out.h5")
            old = b"the previous result, which must survive\n"
            with open(out, "wb") as f:
                f.write(old)
            cmd = " ".join([common.sabat_binary(), kind, os.path.join(self.dir, inp), "-o", out]
                           + extra)
            r = subprocess.run(["bash", "-c", f"trap '' XFSZ; ulimit -f 16; exec {cmd}"],
                               capture_output=True, text=True, timeout=120)
            self.assertEqual(r.returncode, 1, f"{kind}: {r.stderr}")
            self.assertIn("File too large", r.stderr, kind)
            self.assertIn("out.h5", r.stderr, kind)
            self.assertNotIn("HDF5-DIAG", r.stderr, kind)
            self.assertEqual(glob.glob(os.path.join(folder, "*partial*")), [], kind)
            with open(out, "rb") as f:
                self.assertEqual(f.read(), old, f"{kind}: the old file was changed")

    # ------------------------------------------------------- format version 1
    def test_export_columns_as_in_format_1(self):
        """`sabat export --csv` of a member table: the same columns for format 2
        as for format 1 (the CF units map to the same name suffixes)."""
        headers = []
        for h5 in (os.path.join(OLD, "ensemble.h5"), self.ensemble):
            out = os.path.join(self.dir, os.path.basename(h5) + ".csv")
            r = run([common.sabat_binary(), "export", h5, "--csv", out])
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(out) as f:
                headers.append(f.readline().strip().split(","))
        self.assertIn("landing_lat_deg", headers[1])
        self.assertIn("launch_time_unix_s", headers[1])
        # Format 2 has the member fields added since (docs/output-ensemble.md,
        # "Fields added within format 2"); every other column is format 1's,
        # under the same name and in the same order.
        added = [c for c in headers[1] if c not in headers[0]]
        self.assertEqual(sorted(added), sorted(ADDED_IN_FORMAT_2))
        self.assertEqual(headers[0], [c for c in headers[1] if c not in ADDED_IN_FORMAT_2])

    def test_reads_format_version_2(self):
        """Files written by sabat just before format 3 (tests/data/format-v2/):
        sabat-plot draws every figure from them and sabat export reads them."""
        old2 = os.path.join(common.SOURCE, "tests", "data", "format-v2")
        with reader.SabatFile(os.path.join(old2, "ensemble.h5"), "sabat-ensemble") as f:
            self.assertEqual(f.format_version, 2)
            self.assertEqual(f.launch_site(), (78.925, 11.922, 15.5))
        for cmd, name in (("flight", "flight.h5"), ("bands", "ensemble.h5"),
                          ("landing", "ensemble.h5"), ("sensitivity", "ensemble.h5"),
                          ("window", "window.h5")):
            png = os.path.join(self.dir, f"v2-{cmd}.png")
            r = run([SABAT_PLOT, cmd, os.path.join(old2, name), "-o", png])
            self.assertEqual(r.returncode, 0, f"{cmd}: {r.stderr}")
            self.assertGreater(common.png_size(png)[0], 500)
        headers = []
        for h5 in (os.path.join(old2, "ensemble.h5"), self.ensemble):
            out = os.path.join(self.dir, "v2-" + os.path.basename(h5) + ".csv")
            r = run([common.sabat_binary(), "export", h5, "--csv", out])
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(out) as f:
                headers.append(f.readline().strip().split(","))
        # The member table has the same columns in formats 2 and 3, but for
        # the land/sea judgement of each landing, the launch against the
        # model terrain and the time outside the grid that format 3 added.
        added_in_3 = ("landing_gshhg_level", "launch_below_terrain_m", "outside_grid_s",
                      "left_grid_s")
        self.assertEqual(headers[0], [c for c in headers[1] if c not in added_in_3])
        for name in ("flight.h5", "ensemble.h5"):
            out = os.path.join(self.dir, f"v2-{name}.geojson")
            r = run([common.sabat_binary(), "export", os.path.join(old2, name), "--geojson", out])
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(out) as f:
                self.assertGreater(len(json.load(f)["features"]), 1)

    def test_reads_format_version_1(self):
        with reader.SabatFile(os.path.join(OLD, "ensemble.h5"), "sabat-ensemble") as f:
            self.assertEqual(f.format_version, 1)
            self.assertEqual(f.launch_site()[:2], (78.925, 11.922))
            self.assertIn("float_altitude_m", f.member_fields())
        plot = eplot.plot_landing(os.path.join(OLD, "ensemble.h5"), coastlines=False)
        self.assertIn("launch_xy_km", plot.data)
        for cmd, name in (("flight", "flight.h5"), ("bands", "ensemble.h5"),
                          ("landing", "ensemble.h5"), ("sensitivity", "ensemble.h5"),
                          ("window", "window.h5")):
            png = os.path.join(self.dir, f"v1-{cmd}.png")
            r = run([SABAT_PLOT, cmd, os.path.join(OLD, name), "-o", png])
            self.assertEqual(r.returncode, 0, f"{cmd}: {r.stderr}")
            self.assertGreater(common.png_size(png)[0], 500)

    def test_reader_finds_the_datasets_from_the_file(self):
        """sabat-plot takes the time-grid statistics from the file's datasets
        and their long_name/units (the C++ tables), not from a list of its
        own: the file's quantities are the table's (altitude, v_up, over the
        members aloft and over all), and a quantity added to the file (as a
        new row of kSeriesColumns would add it) is found and read as bands
        without an edit to the package."""
        with reader.SabatFile(self.ensemble, "sabat-ensemble") as f:
            series = f.grid_series()
            self.assertEqual(list(series), ["altitude", "altitude_all", "v_up", "v_up_all"])
            self.assertEqual(series["altitude"]["units"], "m")
            self.assertEqual(series["v_up_all"]["long_name"], "vertical speed")
            self.assertEqual(list(series["altitude"]["statistics"]),
                             ["mean", "mean_mcse", "percentiles", "percentiles_mcse", "std"])
            self.assertEqual(list(series["altitude_all"]["statistics"]),
                             ["max", "mean", "mean_mcse", "min", "percentiles",
                              "percentiles_mcse", "std"])
            table = f.datasets("timeseries")
            self.assertEqual(table["n_aloft"]["units"], "1")
            self.assertEqual(table["altitude_percentiles"]["shape"], (181, 5))
        copy = os.path.join(self.dir, "new-quantity.h5")
        with h5py.File(self.ensemble, "r") as a, h5py.File(copy, "w") as b:
            for k, v in a.attrs.items():
                b.attrs[k] = v
            a.copy("timeseries", b)
            ts = b["timeseries"]
            n_t, n_p = ts["altitude_percentiles"].shape
            for stat, shape in (("mean", (n_t,)), ("std", (n_t,)), ("percentiles", (n_t, n_p))):
                ds = ts.create_dataset(f"gas_mass_{stat}", data=np.full(shape, 7.0))
                ds.attrs["units"] = "kg"
                ds.attrs["long_name"] = f"gas mass: {stat} over the kept members aloft"
        with reader.SabatFile(copy, "sabat-ensemble") as f:
            gas = f.grid_series()["gas_mass"]
            self.assertEqual(gas["units"], "kg")
            self.assertEqual(gas["long_name"], "gas mass")
            bands = eplot.read_bands(f, "gas_mass")
            np.testing.assert_array_equal(bands["p50"], np.full(n_t, 7.0))
            with self.assertRaises(reader.SabatFileError) as e:
                eplot.read_bands(f, "film_temperature")
            self.assertIn("gas_mass", str(e.exception))
        # Files of format 1 (no long_name: description) read the same way.
        with reader.SabatFile(os.path.join(OLD, "ensemble.h5"), "sabat-ensemble") as f:
            self.assertIn("altitude", f.grid_series())
            self.assertIn("p95", eplot.read_bands(f, "altitude"))


if __name__ == "__main__":
    unittest.main()
