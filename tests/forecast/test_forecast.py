"""`sabat forecast` against the local mirror of the providers' layouts
(tests/fetch/mirror.py, 127.0.0.1 only), on the shipped example campaign
ensembles/ny-alesund-campaign.toml with few members: the folder holds every
file; the briefing's numbers are those of the HDF5 files; a second run
offline from the cache gives bitwise the same datasets; the ensemble's
first members are the window's best candidate's; a bad key is exit 2
naming it, before any request; a failure leaves no folder (and an older
forecast folder intact).
"""

import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "fetch"))
import mirror  # noqa: E402

SOURCE = mirror.SOURCE
SABAT = os.environ.get("SABAT_BINARY", os.path.join(SOURCE, "build", "sabat"))
CAMPAIGN = os.path.join(SOURCE, "ensembles", "ny-alesund-campaign.toml")
FILES = ["window.h5", "window.csv", "ensemble.h5", "landing.kml", "landing.geojson",
         "briefing.txt", "fetch.json", "campaign.toml"]
PLOTS = ["window.png", "landing.png"]
MEMBERS, ENSEMBLE_MEMBERS = 6, 12


def datasets(path):
    """{name: raw bytes} of every dataset of an HDF5 file."""
    out = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            a = obj[()]
            if isinstance(a, np.ndarray) and a.dtype.kind != "O":
                out[name] = a.dtype.str.encode() + a.tobytes()
            else:  # strings (variable length): by value
                out[name] = repr(a.tolist() if isinstance(a, np.ndarray) else a).encode()

    with h5py.File(path, "r") as f:
        f.visititems(visit)
    return out


def number(text, pattern):
    m = re.search(pattern, text)
    if m is None:
        raise AssertionError(f"{pattern!r} not in the briefing:\n{text}")
    return [float(g) for g in m.groups()]


class ForecastTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="sabat-forecast-test-")
        cls.root = os.path.join(cls.tmp, "root")
        mirror.build(cls.root, os.path.join(cls.tmp, "work"))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def forecast(self, url, out, cache, *extra, campaign=CAMPAIGN, env=None):
        cmd = [SABAT, "forecast", campaign, "-o", out, "--cache", cache,
               "--members", str(MEMBERS), "--ensemble-members", str(ENSEMBLE_MEMBERS),
               "--threads", "2"]
        if url is not None:
            cmd += ["--base-url", url + "/gfs"]
        return subprocess.run(cmd + list(extra), capture_output=True, text=True, timeout=300,
                              env=env)

    def ok(self, r):
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)

    def no_partial(self, parent):
        self.assertEqual(glob.glob(os.path.join(parent, ".*.partial-*")), [])
        self.assertEqual(glob.glob(os.path.join(parent, ".*.old-*")), [])

    def campaign_copy(self, d, edit):
        """The example campaign in d, its files named absolutely, edited by edit(text)."""
        with open(CAMPAIGN) as f:
            text = f.read()
        ens = os.path.join(SOURCE, "ensembles")
        text = re.sub(r'"([A-Za-z0-9.-]+\.(?:toml|geojson))"',
                      lambda m: '"' + os.path.join(ens, m.group(1)) + '"', text)
        text = edit(text)
        path = os.path.join(d, "campaign.toml")
        with open(path, "w") as f:
            f.write(text)
        return path

    # ------------------------------------------------------------------ the run

    def test_folder_briefing_and_offline_rerun(self):
        d = os.path.join(self.tmp, "run")
        os.makedirs(d)
        out, cache = os.path.join(d, "out"), os.path.join(d, "cache")
        with mirror.Mirror(self.root, d) as m:
            r = self.forecast(m.url, out, cache)
            first_requests = len(m.requests())
            url = m.url  # the cache is keyed by URL: the same root, its server then gone
        self.ok(r)
        self.assertGreater(first_requests, 0)
        have = sorted(os.listdir(out))
        for f in FILES:
            self.assertIn(f, have)
            self.assertGreater(os.path.getsize(os.path.join(out, f)), 0, f)
        plots = "drawn" if all(os.path.exists(os.path.join(out, p)) for p in PLOTS) else "not"
        self.assertEqual(plots, "drawn", r.stderr)  # /usr/bin/python3 runs this test
        self.no_partial(d)
        with open(os.path.join(out, "briefing.txt")) as f:
            briefing = f.read()
        self.assertEqual(briefing + f"output: {os.path.abspath(out)}\n", r.stdout)
        self.check_briefing(briefing, out)

        # The same campaign again, offline from the cache, the server gone:
        # the folder is replaced, every dataset bitwise the same.
        before = {f: datasets(os.path.join(out, f)) for f in ("window.h5", "ensemble.h5")}
        with open(os.path.join(out, "landing.geojson"), "rb") as f:
            geojson = f.read()
        r = self.forecast(url, out, cache, "--offline", "--no-plots")
        self.ok(r)
        self.no_partial(d)
        for f, sets in before.items():
            again = datasets(os.path.join(out, f))
            self.assertEqual(sorted(sets), sorted(again))
            self.assertGreater(len(sets), 20)
            for k in sets:
                self.assertEqual(sets[k], again[k], f"{f}: dataset {k} differs")
        with open(os.path.join(out, "landing.geojson"), "rb") as f:
            self.assertEqual(geojson, f.read())
        with open(os.path.join(out, "briefing.txt")) as f:
            b2 = f.read()
        self.assertIn("1 from the cache, 0 bytes downloaded in 0 request(s)", b2)
        self.assertIn("(offline: the cache only)", b2)
        self.assertIn("plots             not drawn (--no-plots)", b2)
        self.assertFalse(os.path.exists(os.path.join(out, "window.png")))

    def check_briefing(self, b, out):
        """Every number of the briefing against the HDF5 files, to the digits printed."""
        with h5py.File(os.path.join(out, "window.h5"), "r") as w, \
                h5py.File(os.path.join(out, "ensemble.h5"), "r") as e:
            risks = w["risks"]
            ranking = list(risks["ranking"][()])
            times = [t.decode() if isinstance(t, bytes) else t for t in risks["launch_time"][()]]
            self.assertEqual(len(times), 3)
            rows = re.findall(r"^\s+(\d+)\s+(\S+Z)\s+(GO|no-go)\s+(\S+)\s+(\S+)\s+(\S+)",
                              b, flags=re.M)
            self.assertEqual(len(rows), 3, b)
            for q, (rank, t, go, fa, fd, deciding) in enumerate(rows):
                c = ranking[q]
                self.assertEqual(int(rank), q + 1)
                self.assertEqual(int(risks["rank"][c]), q + 1)
                self.assertEqual(t, times[c])
                self.assertEqual(go == "GO", bool(risks["go"][c]))
                self.assertAlmostEqual(float(fa), risks["float_altitude_mean_m"][c], delta=0.05)
                self.assertAlmostEqual(float(fd), risks["float_duration_mean_s"][c], delta=0.5)
                dec = risks["deciding_risk"][c]
                self.assertEqual(deciding, dec.decode() if isinstance(dec, bytes) else dec)
            best = ranking[0]
            self.assertIn(f"best candidate: {times[best]}", b)
            # The ensemble is the best candidate's: its launch time, and its
            # first members are the candidate's members (the same draws).
            self.assertIn(f"Ensemble for {times[best]}", b)
            self.assertEqual(e["launch_site/time_unix"][()], risks["launch_time_unix"][best])
            for field in ("float_altitude_m", "landing_lat_deg", "landing_lon_deg",
                          "flight_time_s"):
                np.testing.assert_array_equal(e["members"][field][:MEMBERS],
                                              w["members"][field][best], err_msg=field)
            n, kept, failed = number(b, r"\): (\d+) members, (\d+) kept, (\d+) failed")
            self.assertEqual(n, ENSEMBLE_MEMBERS)
            self.assertEqual(kept, int(np.sum(e["members/kept"][()])))
            self.assertEqual(failed, int(np.sum(e["members/failed"][()])))
            fa = e["distributions/float_altitude_m"]
            got = number(b, r"float altitude +mean ([\d.]+) m, std ([\d.]+) m, min ([\d.]+) m, "
                         r"max ([\d.]+) m \(n (\d+)\)")
            for v, k in zip(got, ("mean", "std", "min", "max", "n")):
                self.assertAlmostEqual(v, fa[k][()], delta=0.05, msg=f"float altitude {k}")
            fd = e["distributions/float_duration_s"]
            got = number(b, r"float duration +mean ([\d.]+) s \(([\d.]+) h\), std ([\d.]+) s, "
                         r"min ([\d.]+) s, max ([\d.]+) s")
            self.assertAlmostEqual(got[0], fd["mean"][()], delta=0.5)
            self.assertAlmostEqual(got[1], fd["mean"][()] / 3600.0, delta=0.005)
            for v, k in zip(got[2:], ("std", "min", "max")):
                self.assertAlmostEqual(v, fd[k][()], delta=0.5, msg=f"float duration {k}")
            land = e["landing"]
            nl, lat, lon = number(b, r"landing zone +(\d+) landings, mean point ([\d.]+) N "
                                     r"([\d.]+) E")
            self.assertEqual(nl, land["n"][()])
            self.assertAlmostEqual(lat, land["mean_lat_deg"][()], delta=0.00005)
            self.assertAlmostEqual(lon, land["mean_lon_deg"][()], delta=0.00005)
            c50, c90 = number(b, r"CEP50 / CEP90 +([\d.]+) km / ([\d.]+) km")
            self.assertAlmostEqual(c50, land["cep50_km"][()], delta=0.005)
            self.assertAlmostEqual(c90, land["cep90_km"][()], delta=0.005)
            self.assertGreater(c90, c50)
            seed = number(b, r"seed (\d+)")[0]
            self.assertEqual(seed, e.attrs["seed"])
            self.assertEqual(seed, w.attrs["seed"])
            self.assertIn(f"sabat             {e.attrs['sabat_version']}", b)
            self.assertIn("cycle             2011-01-10T12Z: as given (data.cycle)", b)
            self.assertIn(f"{MEMBERS} per candidate, {ENSEMBLE_MEMBERS} in the ensemble", b)

    def test_gefs_members_are_the_weather_draws(self):
        """source = "gefs", members 1-2: both forecast members are fetched and the
        ensemble's members draw among them."""
        d = os.path.join(self.tmp, "gefs")
        os.makedirs(d)
        out = os.path.join(d, "out")
        gefs = self.campaign_copy(d, lambda t: t.replace(
            'source = "gfs"', 'source = "gefs"\nmembers = "1-2"'))
        with mirror.Mirror(self.root, d) as m:
            r = self.forecast(None, out, os.path.join(d, "cache"), "--no-plots",
                              "--base-url", m.url + "/gefs", campaign=gefs)
        self.ok(r)
        with open(os.path.join(out, "briefing.txt")) as f:
            b = f.read()
        self.assertIn("gefs cycle 2011-01-10T12Z, steps 120 h, 2 file(s)", b)
        with h5py.File(os.path.join(out, "ensemble.h5"), "r") as e:
            self.assertEqual(sorted(set(e["members/sounding_index"][()].tolist())), [0, 1])
            desc = [x.decode() if isinstance(x, bytes) else x
                    for x in e["soundings/description"][()]]
            self.assertEqual(len(desc), 2)
            self.assertNotEqual(desc[0], desc[1])  # one per forecast member

    # ------------------------------------------------------------ bad input

    def test_bad_keys_exit_2_before_any_request(self):
        d = os.path.join(self.tmp, "bad")
        os.makedirs(d)
        cases = [
            (lambda t: t.replace('cycle = "2011', 'cylce = "2011'), "data.cylce"),
            (lambda t: t.replace("latitude_deg = 78.925", "latitude_deg = 95.0"),
             "site.latitude_deg = 95: must be in [-90, 90]"),
            (lambda t: t.replace('steps = "120"', 'steps = "twelve"'), "data.steps"),
            (lambda t: t.replace('source = "gfs"', 'source = "wyoming"'),
             'data.source = "wyoming"'),
            (lambda t: t.replace("ensemble_members = 200", "ensemble_members = 0"),
             "forecast.ensemble_members = 0"),
            (lambda t: t.replace("min_float_altitude_m", "min_float_altitud_m"),
             "mission.min_float_altitud_m"),
            (lambda t: t.replace("at_sea = 0.50", "at_sea = 1.5"),
             "mission.thresholds.at_sea = 1.5: must be in [0, 1]"),
        ]
        with mirror.Mirror(self.root, d) as m:
            for edit, expected in cases:
                path = self.campaign_copy(d, edit)
                out = os.path.join(d, "out")
                r = self.forecast(m.url, out, os.path.join(d, "cache"), campaign=path)
                self.assertEqual(r.returncode, 2, expected + ": " + r.stdout + r.stderr)
                self.assertIn(expected, r.stderr)
                self.assertIn(path + ":", r.stderr)  # file and line
                self.assertFalse(os.path.exists(out))
            # A campaign given to `sabat window`, a window file to `sabat forecast`.
            r = subprocess.run([SABAT, "window", CAMPAIGN, "-o", os.path.join(d, "w.h5")],
                               capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn("this is a campaign file (it has [data]), not a window file: run it "
                          "with `sabat forecast", r.stderr)
            window = os.path.join(SOURCE, "ensembles", "ny-alesund-2019-window.toml")
            r = self.forecast(m.url, os.path.join(d, "out"), os.path.join(d, "cache"),
                              campaign=window)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn("this is a window file (it has [candidates]), not a campaign file: run "
                          "it with `sabat window", r.stderr)
            self.assertEqual(m.requests(), [])
        self.no_partial(d)

    def test_existing_folder_that_is_no_forecast_is_refused(self):
        d = os.path.join(self.tmp, "notforecast")
        out = os.path.join(d, "out")
        os.makedirs(out)
        with open(os.path.join(out, "keep.txt"), "w") as f:
            f.write("mine")
        r = self.forecast("http://127.0.0.1:9", out, os.path.join(d, "cache"))
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("is not a forecast folder", r.stderr)
        self.assertEqual(os.listdir(out), ["keep.txt"])

    # ------------------------------------------------------------ failures

    def test_failures_leave_no_folder(self):
        d = os.path.join(self.tmp, "fail")
        os.makedirs(d)
        out = os.path.join(d, "out")
        fast = self.campaign_copy(d, lambda t: t.replace(
            'steps = "120"', 'steps = "120"\nretries = 1\nbackoff_s = 0.05'))
        # The server down (nothing listens on port 9), nothing cached.
        r = self.forecast("http://127.0.0.1:9", out, os.path.join(d, "cache1"), "--no-plots",
                          campaign=fast)
        self.assertIn("gave up after 2 attempts", r.stderr)
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("127.0.0.1:9", r.stderr)
        self.assertFalse(os.path.exists(out))
        # Offline, nothing cached.
        r = self.forecast("http://127.0.0.1:9", out, os.path.join(d, "cache2"), "--offline",
                          "--no-plots")
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("cache", r.stderr)
        self.assertFalse(os.path.exists(out))
        # A failure after the runs, with the folder complete but not yet in place.
        with mirror.Mirror(self.root, d) as m:
            r = self.forecast(m.url, out, os.path.join(d, "cache3"), "--no-plots",
                              "--test-fail-before-commit")
            url = m.url
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertFalse(os.path.exists(out))
        self.no_partial(d)
        # SIGTERM with every file in the folder being built, just before the
        # rename (a test hook): the signal handler removes the files and the folder.
        r = self.forecast(url, out, os.path.join(d, "cache3"), "--offline",
                          "--test-signal-before-commit", "15")
        self.assertEqual(r.returncode, -15, r.stderr)
        self.assertFalse(os.path.exists(out))
        self.no_partial(d)
        # A previous forecast stays as it was when the next one fails.
        r = self.forecast(url, out, os.path.join(d, "cache3"), "--offline", "--no-plots")
        self.ok(r)
        with open(os.path.join(out, "briefing.txt")) as f:
            old = f.read()
        r = self.forecast(url, out, os.path.join(d, "cache4"), "--offline", "--no-plots")
        self.assertEqual(r.returncode, 1, r.stderr)
        with open(os.path.join(out, "briefing.txt")) as f:
            self.assertEqual(old, f.read())
        self.no_partial(d)

    def test_latest_cycle_and_without_python(self):
        """cycle = "latest" (the mirror's 18 UTC cycle has f000 only): the briefing says
        which cycle was taken and why; without Python the folder is complete and says so."""
        d = os.path.join(self.tmp, "nopython")
        os.makedirs(d)
        out = os.path.join(d, "out")
        latest = self.campaign_copy(d, lambda t: t.replace(
            'cycle = "2011-01-10T12Z"', 'cycle = "latest"\nnow = "2011-01-11T01:00Z"'))
        with mirror.Mirror(self.root, d) as m:
            r = self.forecast(m.url, out, os.path.join(d, "cache"), campaign=latest,
                              env=dict(os.environ, SABAT_PYTHON="/nonexistent/python3"))
        self.ok(r)
        with open(os.path.join(out, "briefing.txt")) as f:
            b = f.read()
        self.assertIn("cycle             2011-01-10T12Z: the newest with all 1 requested step(s); "
                      "skipped 2011-01-11T00Z (", b)
        self.assertIn("; skipped 2011-01-10T18Z (", b)
        self.assertIn("not published, HTTP 404)", b)
        self.assertIn("not drawn: no Python at /nonexistent/python3", b)
        for p in PLOTS:
            self.assertFalse(os.path.exists(os.path.join(out, p)))
        for f in FILES:
            self.assertTrue(os.path.exists(os.path.join(out, f)), f)


if __name__ == "__main__":
    unittest.main(verbosity=2)
