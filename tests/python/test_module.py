"""The Python module sabat, used as in a notebook (docs/python.md): a small
ensemble, a flight and a short window run from Python and checked against
the same runs of the sabat executable (every array bitwise equal), errors
raised with the executable's messages, the GIL released while flights run.

Run by CTest (python_module) with PYTHONPATH=<build>/python and
SABAT_BINARY=<build>/sabat."""

import os
import re
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import h5py
import numpy as np
import xarray as xr

import sabat

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
ENSEMBLES = os.path.join(SOURCE, "ensembles")
GFS = os.path.join(ENSEMBLES, "gfs-2011-01-15-ensemble.toml")
DECEMBER = os.path.join(ENSEMBLES, "ny-alesund-december.toml")
FLIGHT = os.path.join(ENSEMBLES, "isa-per-axis.toml")
BINARY = os.environ.get("SABAT_BINARY", os.path.join(SOURCE, "build", "sabat"))


def cli(*args):
    return subprocess.run([BINARY, *args], capture_output=True, text=True, timeout=300)


def datasets(path):
    """{name: numpy array} of every dataset in an HDF5 file."""
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out


def same_bits(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind in "fiubMm":
        return a.tobytes() == b.tobytes()  # bitwise (NaN payloads, signed zeros)
    return bool(np.all(a == b))


# Datasets that record the run rather than its results.
RUN_FACTS = re.compile(r"(^|/)(wall_s|threads|command|created|run_info)$")


class ModuleTest(unittest.TestCase):
    tmp = None

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="sabat-python-test-")

    def assert_files_equal(self, py_path, cli_path):
        a, b = datasets(py_path), datasets(cli_path)
        self.assertEqual(sorted(a), sorted(b), "the same datasets")
        compared = 0
        for name in a:
            if RUN_FACTS.search(name):
                continue
            self.assertTrue(same_bits(a[name], b[name]), f"/{name} differs")
            compared += 1
        self.assertGreater(compared, 20)

    def test_ensemble_against_cli(self):
        # In memory (no output kept), as in a notebook.
        res = sabat.run_ensemble(GFS, members=20, seed=7, threads=2)
        self.assertIsNone(res.path)
        self.assertEqual(res.status, "ok", res.message)
        for g in ("timeseries", "landing", "members"):
            self.assertIsInstance(res[g], xr.Dataset)
        self.assertEqual(res["members"].sizes["member"], 20)
        self.assertEqual(res.summary["n_members"], 20)
        self.assertIn("landing", res.report.lower())
        self.assertEqual(int(res.attrs["seed"]), 7)

        cli_out = os.path.join(self.tmp, "gfs-cli.h5")
        r = cli("ensemble", GFS, "--members", "20", "--seed", "7", "--threads", "1", "--quiet",
                "-o", cli_out)
        self.assertEqual(r.returncode, 0, r.stderr)
        # Every dataset of the loaded groups is the CLI file's, bit for bit
        # (and on 2 threads against the CLI's 1).
        ref = sabat.open_groups(cli_out, load=True)
        self.assertEqual(sorted(res), sorted(ref))
        n = 0
        for g, ds in res.items():
            for v in ds.variables:
                if RUN_FACTS.search(f"{g}/{v}"):
                    continue
                self.assertTrue(same_bits(ds[v].values, ref[g][v].values), f"{g}/{v} differs")
                n += 1
        self.assertGreater(n, 100)
        self.assertTrue(np.isfinite(res["landing"]["east_km"].values).all())

        # A kept output: the file itself equals the CLI's.
        py_out = os.path.join(self.tmp, "gfs-py.h5")
        kept = sabat.run_ensemble(GFS, members=20, seed=7, threads=1, output=py_out)
        self.assertEqual(kept.path, py_out)
        self.assert_files_equal(py_out, cli_out)

    def test_flight_against_cli(self):
        py_out = os.path.join(self.tmp, "flight-py.h5")
        res = sabat.run_flight(FLIGHT, output=py_out)
        self.assertEqual(res.status, "ok", res.message)
        self.assertGreater(res["trajectory"].sizes[next(iter(res["trajectory"].sizes))], 100)
        self.assertIn("float_altitude_m", res.summary)
        cli_out = os.path.join(self.tmp, "flight-cli.h5")
        r = cli("fly", FLIGHT, "-o", cli_out, "-q")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_files_equal(py_out, cli_out)

    def test_window_against_cli(self):
        # The shipped window study cut to its first three days, 3 members each.
        with open(os.path.join(ENSEMBLES, "ny-alesund-2019-window.toml")) as f:
            text = f.read()
        text = text.replace('to = "2020-08-31T12:00:00Z"', 'to = "2019-01-03T12:00:00Z"')
        for rel in ("isa-per-axis.toml", "../soundings/ny-alesund", "svalbard-recovery.geojson",
                    "longyearbyen-forbidden.geojson"):
            text = text.replace(f'"{rel}"', '"' + os.path.normpath(os.path.join(ENSEMBLES, rel)) + '"')
        window = os.path.join(self.tmp, "window.toml")
        with open(window, "w") as f:
            f.write(text)
        calls = []
        py_out = os.path.join(self.tmp, "window-py.h5")
        res = sabat.run_window(window, members=3, threads=2, output=py_out,
                               progress=lambda d, n: calls.append((d, n)))
        self.assertEqual(res.status, "ok")
        self.assertIn("2019-01-0", res.report)
        self.assertEqual(calls[-1][0], calls[-1][1])
        cli_out = os.path.join(self.tmp, "window-cli.h5")
        r = cli("window", window, "--members", "3", "--threads", "1", "--quiet", "-o", cli_out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_files_equal(py_out, cli_out)

    def test_errors_carry_the_cli_messages(self):
        # A misspelled key: the executable's message, word for word.
        bad = os.path.join(self.tmp, "bad.toml")
        with open(GFS) as f:
            text = f.read()
        text = text.replace("flight = \"gfs-2011-01-15.toml\"",
                            "flight = \"" + os.path.join(ENSEMBLES, "gfs-2011-01-15.toml") + "\"")
        with open(bad, "w") as f:
            f.write(text.replace("max_failed_fraction = 0.1", "max_failed_fractoin = 0.1"))
        r = cli("ensemble", bad, "--members", "2", "--quiet", "-o", os.path.join(self.tmp, "x.h5"))
        self.assertEqual(r.returncode, 2)
        cli_message = r.stderr.strip().removeprefix("sabat: error: ")
        self.assertIn("max_failed_fractoin", cli_message)
        with self.assertRaises(sabat.InputError) as cm:
            sabat.run_ensemble(bad, members=2)
        self.assertEqual(str(cm.exception), cli_message)
        self.assertIsInstance(cm.exception, ValueError)

        # An override out of bounds: name, value and bound.
        with self.assertRaisesRegex(sabat.InputError, r"^members = 0: must be an integer >= 1$"):
            sabat.run_ensemble(GFS, members=0)
        with self.assertRaisesRegex(sabat.InputError, r"^seed = -1: must be an integer >= 0$"):
            sabat.run_ensemble(GFS, seed=-1)
        # A missing file names it.
        with self.assertRaisesRegex(sabat.InputError, "no-such-file.toml"):
            sabat.run_ensemble(os.path.join(self.tmp, "no-such-file.toml"))
        # No half-written output after an error.
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "x.h5")))

    def test_gil_released_while_flights_run(self):
        # A Python thread ticks every millisecond while 500 December members
        # fly (about 0.8 s on one thread of an idle machine): with the GIL
        # held it would not run at all between the start and the end of the
        # call (one gap as long as the run).
        ticks = []
        stop = threading.Event()

        def ticker():
            while not stop.is_set():
                ticks.append(time.monotonic())
                time.sleep(0.001)

        th = threading.Thread(target=ticker)
        th.start()
        time.sleep(0.05)
        t0 = time.monotonic()
        res = sabat.run_ensemble(DECEMBER, members=500, threads=1)
        t1 = time.monotonic()
        stop.set()
        th.join()
        self.assertEqual(res.status, "ok", res.message)
        self.assertGreater(t1 - t0, 0.4, "the run is long enough to tell")
        inside = np.array([t for t in ticks if t0 < t < t1])
        # At least a tenth of the possible ticks, and no gap longer than 0.25 s.
        self.assertGreater(len(inside), 0.1 * (t1 - t0) / 0.001, f"{len(inside)} ticks in {t1 - t0:.2f} s")
        gaps = np.diff(np.concatenate([[t0], inside, [t1]]))
        self.assertLess(gaps.max(), 0.25)
        print(f"GIL: {len(inside)} ticks of another thread during a {t1 - t0:.2f} s run, "
              f"longest gap {gaps.max() * 1000:.0f} ms")


if __name__ == "__main__":
    unittest.main(verbosity=2)
