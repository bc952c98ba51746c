"""sabat export: KML parses as XML, GeoJSON is structurally valid (types,
closed rings, lon/lat order, longitudes in range), antimeridian split, CSV
equals the HDF5 data, bad input exits 2."""

import csv
import json
import os
import unittest
import xml.etree.ElementTree as ET

import h5py
import numpy as np

import common
from common import run

KML = "{http://www.opengis.net/kml/2.2}"
GX = "{http://www.google.com/kml/ext/2.2}"


def sabat(*args):
    return run([common.sabat_binary()] + list(args))


def check_position(test, pos, dims=(2, 3)):
    test.assertIn(len(pos), dims)
    lon, lat = pos[0], pos[1]
    test.assertTrue(-180.0 <= lon <= 180.0, f"longitude {lon}")
    test.assertTrue(-90.0 <= lat <= 90.0, f"latitude {lat}")


def validate_geojson(test, doc):
    """Structural RFC 7946 checks; returns features by kind."""
    test.assertEqual(doc["type"], "FeatureCollection")
    by_kind = {}
    for feat in doc["features"]:
        test.assertEqual(feat["type"], "Feature")
        test.assertIn("properties", feat)
        g = feat["geometry"]
        t, c = g["type"], g["coordinates"]
        if t == "Point":
            check_position(test, c)
        elif t == "LineString":
            test.assertGreaterEqual(len(c), 2)
            for p in c:
                check_position(test, p)
        elif t == "MultiLineString":
            for line in c:
                test.assertGreaterEqual(len(line), 2)
                for p in line:
                    check_position(test, p)
        elif t in ("Polygon", "MultiPolygon"):
            polys = [c] if t == "Polygon" else c
            for poly in polys:
                for ring in poly:
                    test.assertGreaterEqual(len(ring), 4)
                    test.assertEqual(ring[0], ring[-1], "closed ring")
                    for p in ring:
                        check_position(test, p)
                exterior = np.array(poly[0])
                area = 0.5 * np.sum(exterior[:-1, 0] * exterior[1:, 1] - exterior[1:, 0] * exterior[:-1, 1])
                test.assertGreater(area, 0.0, "exterior ring counter-clockwise")
        else:
            test.fail(f"unexpected geometry {t}")
        by_kind.setdefault(feat["properties"]["kind"], []).append(feat)
    return by_kind


def synthetic_flight(path, lon):
    """A minimal sabat-flight file whose track has the given longitudes."""
    n = len(lon)
    with h5py.File(path, "w") as f:
        f.attrs["file_type"] = "sabat-flight"
        f.attrs["format_version"] = np.int64(1)
        f.attrs["launch_time"] = "2020-01-01T00:00:00Z"
        t = f.create_group("trajectory")
        t["time"] = np.arange(n) * 60.0
        t["latitude"] = np.linspace(60.0, 61.0, n)
        t["longitude"] = np.asarray(lon, float)
        t["altitude"] = np.full(n, 30000.0)
        e = f.create_group("events")
        e.create_dataset("kind", data=np.array(["launch"], dtype=h5py.string_dtype()))
        for k, v in (("time", 0.0), ("latitude", 60.0), ("longitude", lon[0]), ("altitude", 30000.0),
                     ("value", 0.0)):
            e[k] = np.array([v])
        f.create_group("summary")


class ExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = common.tempdir()
        cls.dir = cls.tmp.name
        cls.flight = common.make_flight(cls.dir)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def out(self, name):
        return os.path.join(self.dir, name)

    def test_flight_kml_geojson_csv(self):
        r = sabat("export", self.flight, "--kml", self.out("f.kml"), "--geojson", self.out("f.geojson"),
                  "--csv", self.out("f.csv"))
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(self.flight, "r") as f:
            lat, lon = f["trajectory/latitude"][:], f["trajectory/longitude"][:]
            alt, t = f["trajectory/altitude"][:], f["trajectory/time"][:]
            n_events = len(f["events/kind"])
        with h5py.File(self.flight, "r") as f:
            t0 = float(f["launch_site/time_unix"][()])
        # KML: well-formed, one dated track (gx:Track: Google Earth's time
        # slider) with all points in lon lat alt order, one <when> each.
        root = ET.parse(self.out("f.kml")).getroot()
        self.assertEqual(root.tag, KML + "kml")
        tracks = root.findall(f".//{GX}Track")
        self.assertEqual(len(tracks), 1)
        self.assertEqual(root.findall(f".//{KML}LineString"), [])
        pts = np.array([[float(v) for v in c.text.split()] for c in tracks[0].findall(f"{GX}coord")])
        np.testing.assert_allclose(pts[:, 0], lon, atol=1e-7)
        np.testing.assert_allclose(pts[:, 1], lat, atol=1e-7)
        np.testing.assert_allclose(pts[:, 2], alt, atol=0.05)
        whens = [w.text for w in tracks[0].findall(f"{KML}when")]
        self.assertEqual(len(whens), len(t))
        when_s = np.array([np.datetime64(w.rstrip("Z"), "s").astype(np.int64) for w in whens])
        # ISO 8601 to the second: within 0.5 s (rounding) of launch + t.
        np.testing.assert_allclose(when_s, t0 + t, atol=0.51)
        self.assertEqual(whens[0], np.datetime_as_string(np.datetime64(int(round(t0)), "s")) + "Z")
        names = [p.find(f"{KML}name").text for p in root.iter(KML + "Placemark")]
        self.assertIn("launch site", names)
        site = [p for p in root.iter(KML + "Placemark") if p.find(f"{KML}name").text == "launch site"]
        self.assertEqual(site[0].find(f"{KML}TimeStamp/{KML}when").text, whens[0])
        # GeoJSON.
        with open(self.out("f.geojson")) as fh:
            doc = json.load(fh)
        kinds = validate_geojson(self, doc)
        track = kinds["track"][0]["geometry"]
        self.assertEqual(track["type"], "LineString")
        c = np.array(track["coordinates"])
        np.testing.assert_allclose(c[:, 0], lon, atol=1e-7)  # lon first
        np.testing.assert_allclose(c[:, 1], lat, atol=1e-7)
        self.assertEqual(len(kinds["launch"]), 1)
        self.assertEqual(len(kinds["event"]), n_events - 1)  # launch is the launch site
        # CSV: the trajectory.
        with open(self.out("f.csv")) as fh:
            rows = list(csv.DictReader(fh))
        self.assertEqual(len(rows), len(t))
        np.testing.assert_allclose([float(r["time_s"]) for r in rows], t)
        np.testing.assert_allclose([float(r["altitude_m"]) for r in rows], alt, rtol=1e-9)

    def test_antimeridian_split(self):
        lon = [178.0, 179.0, 179.8, -179.6, -178.0, -177.0, 179.5, 178.0]
        path = self.out("cross.h5")
        synthetic_flight(path, lon)
        r = sabat("export", path, "--geojson", self.out("c.geojson"), "--kml", self.out("c.kml"))
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(self.out("c.geojson")) as fh:
            doc = json.load(fh)
        kinds = validate_geojson(self, doc)
        g = kinds["track"][0]["geometry"]
        self.assertEqual(g["type"], "MultiLineString")
        lines = g["coordinates"]
        self.assertEqual(len(lines), 3)  # east -> west -> east again
        self.assertEqual(lines[0][-1][0], 180.0)
        self.assertEqual(lines[1][0][0], -180.0)
        self.assertEqual(lines[1][-1][0], -180.0)
        self.assertEqual(lines[2][0][0], 180.0)
        # The crossing latitude is interpolated between the neighbouring points.
        lat = np.linspace(60.0, 61.0, len(lon))
        f = (180.0 - 179.8) / (180.4 - 179.8)
        self.assertAlmostEqual(lines[0][-1][1], lat[2] + f * (lat[3] - lat[2]), places=6)
        self.assertEqual(lines[0][-1][1], lines[1][0][1])
        for line in lines:
            lons = [p[0] for p in line]
            self.assertLess(max(lons) - min(lons), 180.0, "no segment jumps across the map")
        # Every data point is present.
        self.assertEqual(sum(len(s) for s in lines), len(lon) + 4)
        root = ET.parse(self.out("c.kml")).getroot()
        self.assertEqual(len(root.findall(f".//{KML}LineString")), 3)

    def test_bad_input(self):
        text = self.out("t.h5")
        with open(text, "w") as fh:
            fh.write("x")
        r = sabat("export", text, "--kml", self.out("x.kml"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("not an HDF5 file", r.stderr)
        old = self.out("old.h5")
        with h5py.File(old, "w") as f:
            f.attrs["file_type"] = "sabat-flight"
            f.attrs["format_version"] = np.int64(0)
        r = sabat("export", old, "--geojson", self.out("x.geojson"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("format version 0 is older", r.stderr)
        other = self.out("other.h5")
        with h5py.File(other, "w") as f:
            f.attrs["file_type"] = "something"
        r = sabat("export", other, "--csv", self.out("x.csv"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("expected file_type 'sabat-flight', 'sabat-ensemble' or 'sabat-window'", r.stderr)
        self.assertFalse(any(os.path.exists(self.out(n)) for n in ("x.kml", "x.geojson", "x.csv")))


class EnsembleExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        from test_ensemble_plots import make_ensemble
        cls.tmp = common.tempdir()
        cls.dir = cls.tmp.name
        cls.h5 = make_ensemble(cls.dir)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_ensemble_exports(self):
        gj, kml, csvp = (os.path.join(self.dir, n) for n in ("e.geojson", "e.kml", "e.csv"))
        r = sabat("export", self.h5, "--geojson", gj, "--kml", kml, "--csv", csvp, "--members", "0,3,5")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(gj) as fh:
            kinds = validate_geojson(self, json.load(fh))
        with h5py.File(self.h5, "r") as f:
            n_land = int(np.sum(np.isfinite(f["members/landing_lat_deg"][:])))
            ids = f["members/id"][:]
            sampled = f["members/sampled"][:]
            mean = (float(f["landing/mean_lon_deg"][()]), float(f["landing/mean_lat_deg"][()]))
        self.assertEqual([t["properties"]["name"] for t in kinds["track"]],
                         ["member 0", "member 3", "member 5"])
        self.assertEqual(len(kinds["landing"]), n_land)
        self.assertEqual(len(kinds["launch"]), 1)
        self.assertEqual(sorted(e["properties"]["sigma"] for e in kinds["ellipse"]), [1.0, 2.0, 3.0])
        m = kinds["mean_landing"][0]["geometry"]["coordinates"]
        self.assertAlmostEqual(m[0], mean[0], places=6)
        self.assertAlmostEqual(m[1], mean[1], places=6)
        # KML: the three member tracks dated (gx:Track), landings time-stamped.
        root = ET.parse(kml).getroot()
        tracks = root.findall(f".//{GX}Track")
        self.assertEqual(len(tracks), 3)
        for tr in tracks:
            self.assertEqual(len(tr.findall(f"{KML}when")), len(tr.findall(f"{GX}coord")))
            self.assertGreater(len(tr.findall(f"{KML}when")), 1)
        stamps = root.findall(f".//{KML}Placemark/{KML}TimeStamp")
        self.assertGreaterEqual(len(stamps), n_land)
        with open(csvp) as fh:
            rows = list(csv.DictReader(fh))
        self.assertEqual([int(r["id"]) for r in rows], list(ids))
        np.testing.assert_allclose([float(r["sampled.gas.free_lift"]) for r in rows], sampled[:, 0],
                                   rtol=1e-9)
        r = sabat("export", self.h5, "--geojson", gj, "--members", "999")
        self.assertEqual(r.returncode, 2)
        self.assertIn("member 999 is not in the file", r.stderr)


class WindowExportTest(unittest.TestCase):
    """`sabat export` of a launch-window file: the candidate table as CSV, the
    landing points, mean landing points and 2-sigma ellipses of each candidate
    as GeoJSON and KML; for the current format (candidates along a dimension)
    and the older ones (a group per candidate, tests/data/format-v1 and -v2)."""

    @classmethod
    def setUpClass(cls):
        from test_window_plots import make_window
        cls.tmp = common.tempdir()
        cls.dir = cls.tmp.name
        cls.h5 = make_window(cls.dir)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def check_window(self, h5, tag):
        gj, kml, csvp = (os.path.join(self.dir, f"{tag}.{n}") for n in ("geojson", "kml", "csv"))
        r = sabat("export", h5, "--geojson", gj, "--kml", kml, "--csv", csvp)
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(h5, "r") as f:
            version = int(f.attrs["format_version"])
            risks = {k: f["risks"][k][:] for k in ("go", "p_at_sea", "landing_mean_lat_deg",
                                                    "landing_mean_lon_deg", "rank")}
            when = [v.decode() if isinstance(v, bytes) else str(v)
                    for v in f["risks/launch_time"][:]]
            deciding = [v.decode() if isinstance(v, bytes) else str(v)
                        for v in f["risks/deciding_risk"][:]]
            if version >= 3:
                land = f["members/landing_lat_deg"][:]
                n_land = [int(np.sum(np.isfinite(row))) for row in land]
            else:
                n_land = [int(np.sum(np.isfinite(f[f"candidates/{k:04d}/members/landing_lat_deg"][:])))
                          for k in range(len(when))]
        # CSV: one row per candidate in launch-time order, the /risks values.
        with open(csvp) as fh:
            rows = list(csv.DictReader(fh))
        self.assertEqual([r["launch_time"] for r in rows], when)
        self.assertEqual([r["deciding_risk"] for r in rows], deciding)
        self.assertEqual([int(r["go"]) for r in rows], [int(g) for g in risks["go"]])
        self.assertEqual([int(r["rank"]) for r in rows], [int(x) for x in risks["rank"]])
        np.testing.assert_allclose([float(r["p_at_sea"]) for r in rows], risks["p_at_sea"],
                                   rtol=1e-9)
        for col in ("float_altitude_mean_m", "p_float_too_low_lo", "k_at_sea", "members"):
            self.assertIn(col, rows[0], tag)
        self.assertNotIn("candidate", rows[0])  # the row number, not a column
        # GeoJSON: each candidate's member landings, its mean point and ellipse.
        with open(gj) as fh:
            kinds = validate_geojson(self, json.load(fh))
        self.assertEqual(len(kinds["landing"]), sum(n_land))
        self.assertGreater(sum(n_land), 0)
        for k, t in enumerate(when):
            mine = [p for p in kinds["landing"] if p["properties"]["name"].startswith(t + " ")]
            self.assertEqual(len(mine), n_land[k], t)
            if mine:
                verdict = "GO" if risks["go"][k] else "no-go"
                self.assertIn(f"{verdict} (deciding risk {deciding[k]})",
                              mine[0]["properties"]["description"])
        finite = np.isfinite(risks["landing_mean_lat_deg"])
        self.assertEqual(len(kinds.get("mean_landing", [])), int(finite.sum()))
        for p in kinds.get("mean_landing", []):
            k = when.index(p["properties"]["name"].split(" ")[0])
            self.assertAlmostEqual(p["geometry"]["coordinates"][1],
                                   risks["landing_mean_lat_deg"][k], places=6)
            self.assertAlmostEqual(p["geometry"]["coordinates"][0],
                                   risks["landing_mean_lon_deg"][k], places=6)
        self.assertEqual({e["properties"]["sigma"] for e in kinds.get("ellipse", [])} or {2.0},
                         {2.0})
        ET.parse(kml)

    def test_window_exports(self):
        self.check_window(self.h5, "v3")

    def test_older_window_formats(self):
        for version in (1, 2):
            old = os.path.join(common.SOURCE, "tests", "data", f"format-v{version}", "window.h5")
            self.check_window(old, f"v{version}")


if __name__ == "__main__":
    unittest.main()
