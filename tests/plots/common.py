"""Shared set-up of the plot and export tests: paths, a short flight run by
the sabat binary, synthetic files and small helpers."""

import os
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
SCRIPTS = os.path.join(SOURCE, "scripts")
SABAT_PLOT = os.path.join(SCRIPTS, "sabat-plot")
sys.path.insert(0, SCRIPTS)


def sabat_binary():
    """The sabat executable (environment SABAT_BINARY, set by CTest)."""
    path = os.environ.get("SABAT_BINARY", os.path.join(SOURCE, "build", "sabat"))
    if not os.path.exists(path):
        raise RuntimeError(f"sabat binary not found at {path}; set SABAT_BINARY")
    return path


#: A 1 h flight of the paper's balloon in US76, sampled every 30 s.
SHORT_FLIGHT_TOML = """\
name = "test flight, {drag}"

[launch]
time = "2020-06-21T12:00:00Z"
latitude_deg = 78.925
longitude_deg = 11.922
elevation_m = 15.5

[atmosphere]
model = "us76"

[balloon]
volume_m3 = 340000.0
film_mass_kg = 1400.0
c_add = 0.5

[payload]
mass_kg = 2000.0

[ballast]
mass_kg = 400.0
reserve_kg = 50.0

[gas]
free_lift = 0.12

[drag]
model = "{drag}"

[termination]
max_flight_time_s = 3600.0

[integrator]
output_interval_s = 30.0
"""


def run(cmd, **kw):
    """Runs a command, returns CompletedProcess with text stdout/stderr."""
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, **kw)


def make_flight(folder, drag="per-axis"):
    """Writes the short flight file and runs `sabat fly` on it; returns the .h5 path."""
    toml = os.path.join(folder, f"flight-{drag}.toml")
    with open(toml, "w") as f:
        f.write(SHORT_FLIGHT_TOML.format(drag=drag))
    out = os.path.join(folder, f"flight-{drag}.h5")
    r = run([sabat_binary(), "fly", toml, "-o", out, "-q"])
    if r.returncode != 0 or not os.path.exists(out):
        raise RuntimeError(f"sabat fly failed ({r.returncode}): {r.stderr}")
    return out


def png_size(path):
    """(width, height) in pixels from a PNG's IHDR chunk."""
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n":
        raise AssertionError(f"{path} is not a PNG")
    return struct.unpack(">II", head[16:24])


def tempdir():
    """A temporary folder removed at exit."""
    return tempfile.TemporaryDirectory(prefix="sabat-plot-test-")
