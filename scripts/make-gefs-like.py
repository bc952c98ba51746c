#!/usr/bin/python3
"""Writes a SYNTHETIC GEFS-like forecast for the sliding-window benchmark.

Not real weather: the shipped GFS 2.5 deg analysis-like file
(weather/gfs/gfs.t12z.pgrbf120.2p5deg.grib2, valid 2011-01-15 12 UTC) is
interpolated bilinearly to a 0.5 deg southern-hemisphere grid (90 S .. 0,
720 x 181 points) on its 26 isobaric levels (1000 .. 10 hPa) and made to
vary in time and between members:

- the isobaric fields (gh, t, u, v) turn about the pole with the time at a
  member's own rate (westward, 8 + 1.5 m deg/day for member m), as a
  travelling planetary-wave pattern would; heights stay monotonic and in
  range because each column is a real one moved;
- the eddy part of u and v (the departure from the zonal mean) is scaled by
  1 + 0.2 sin(2 pi t / 5 d + m), and t gets +1.5 K sin(2 pi t / 10 d + m);
- the surface fields (orog, sp, 2t, 10u, 10v) are the source's, fixed: the
  terrain does not move.

One file per member and valid time, as GEFS distributes them
(gepMM.t12z.pgrb2.0p50.fHHH): cycle 2011-01-15 12 UTC, steps 0 .. 6 (n - 1) h,
members 0 .. M - 1 (GRIB2 product template 4.1, perturbationNumber),
simple packing at 12 bits per value (gh within 0.5 m, t 0.02 K, wind 0.03 m/s).
The default (120 valid times, 3 members) writes 360 files, 7.7 GB.

Usage: scripts/make-gefs-like.py OUT_DIR [--times 120] [--members 3]
Needs python3-eccodes and python3-numpy (Debian).
"""
import argparse
import os
import sys

import numpy as np
import eccodes as ec

SRC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "weather", "gfs",
                   "gfs.t12z.pgrbf120.2p5deg.grib2")
ISO = ("gh", "t", "u", "v")
SURF = {("orog", "surface"), ("sp", "surface"), ("2t", "heightAboveGround"),
        ("10u", "heightAboveGround"), ("10v", "heightAboveGround")}
NI, NJ, D = 720, 181, 0.5  # 0.5 deg, 0 .. 359.5 E, 0 .. 90 S


def read_source():
    fields = {}
    ec.codes_grib_multi_support_on()  # GFS packs u and v into one message
    with open(SRC, "rb") as f:
        while True:
            h = ec.codes_grib_new_from_file(f)
            if h is None:
                break
            name = ec.codes_get(h, "shortName")
            lt = ec.codes_get(h, "typeOfLevel")
            lev = ec.codes_get(h, "level")
            if (lt == "isobaricInhPa" and name in ISO) or (name, lt) in SURF:
                ni, nj = ec.codes_get(h, "Ni"), ec.codes_get(h, "Nj")
                v = ec.codes_get_values(h).reshape(nj, ni)  # north to south, 0 .. 357.5 E
                meta = {k: ec.codes_get(h, k, int) for k in COPY + ("typeOfSecondFixedSurface",)}
                fields[(name, lt, lev)] = (np.ascontiguousarray(v[::-1]), meta)
            ec.codes_release(h)
    return fields


def interp(src, lon_shift_deg):
    """Bilinear from the 2.5 deg source (south to north, 0 .. 357.5 E) to the
    0.5 deg grid (north to south rows 0 .. 90 S, 0 .. 359.5 E), the source
    turned east by lon_shift_deg."""
    nj, ni = src.shape
    lat = -np.arange(NJ) * D  # 0 .. -90
    lon = np.arange(NI) * D - lon_shift_deg
    y = (lat + 90.0) / (180.0 / (nj - 1))
    x = np.mod(lon, 360.0) / (360.0 / ni)
    j0 = np.minimum(np.floor(y).astype(int), nj - 2)
    wy = (y - j0)[:, None]
    i0 = np.floor(x).astype(int) % ni
    i1 = (i0 + 1) % ni
    wx = (x - np.floor(x))[None, :]
    a = src[j0][:, i0] * (1 - wx) + src[j0][:, i1] * wx
    b = src[j0 + 1][:, i0] * (1 - wx) + src[j0 + 1][:, i1] * wx
    return a * (1 - wy) + b * wy


COPY = ("centre", "discipline", "parameterCategory", "parameterNumber",
        "typeOfFirstFixedSurface", "scaleFactorOfFirstFixedSurface",
        "scaledValueOfFirstFixedSurface")


def template(h, member, n_members):
    """A fresh GRIB2 message (ecCodes' sample) with the source field's
    parameter and level, the 0.5 deg grid, simple packing and the member."""
    t = ec.codes_grib_new_from_samples("GRIB2")
    ec.codes_set(t, "productDefinitionTemplateNumber", 1)
    for k in COPY:
        ec.codes_set(t, k, h[k])
    if h["typeOfSecondFixedSurface"] != 255:
        ec.codes_set(t, "typeOfSecondFixedSurface", h["typeOfSecondFixedSurface"])
    ec.codes_set(t, "gridType", "regular_ll")
    for k, v in (("Ni", NI), ("Nj", NJ), ("iScansNegatively", 0), ("jScansPositively", 0),
                 ("latitudeOfFirstGridPointInDegrees", 0.0),
                 ("longitudeOfFirstGridPointInDegrees", 0.0),
                 ("latitudeOfLastGridPointInDegrees", -90.0),
                 ("longitudeOfLastGridPointInDegrees", 359.5),
                 ("iDirectionIncrementInDegrees", D), ("jDirectionIncrementInDegrees", D)):
        ec.codes_set(t, k, v)
    ec.codes_set(t, "packingType", "grid_simple")
    ec.codes_set(t, "bitsPerValue", 12)
    ec.codes_set(t, "typeOfEnsembleForecast", 1 if member == 0 else 3)
    ec.codes_set(t, "perturbationNumber", member)
    ec.codes_set(t, "numberOfForecastsInEnsemble", n_members)
    ec.codes_set(t, "dataDate", 20110115)
    ec.codes_set(t, "dataTime", 1200)
    ec.codes_set(t, "stepUnits", "h")
    return t


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--times", type=int, default=120)
    ap.add_argument("--members", type=int, default=3)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    src = read_source()
    keys = sorted(src)
    surf_fixed = {k: interp(src[k][0], 0.0) for k in keys if k[0] not in ISO}
    for m in range(a.members):
        temps = {k: template(src[k][1], m, a.members) for k in keys}
        rate = 8.0 + 1.5 * m  # [deg/day] westward
        for n in range(a.times):
            step = 6 * n
            days = step / 24.0
            shift = -rate * days
            eddy = 1.0 + 0.2 * np.sin(2 * np.pi * days / 5.0 + m)
            dT = 1.5 * np.sin(2 * np.pi * days / 10.0 + m)
            path = os.path.join(a.out, f"gep{m:02d}.t12z.pgrb2.0p50.f{step:03d}")
            with open(path + ".part", "wb") as f:
                for k in keys:
                    name = k[0]
                    if name in ISO:
                        v = interp(src[k][0], shift)
                        if name in ("u", "v"):
                            zm = v.mean(axis=1, keepdims=True)
                            v = zm + eddy * (v - zm)
                        elif name == "t":
                            v = v + dT
                    else:
                        v = surf_fixed[k]
                    h = ec.codes_clone(temps[k])
                    ec.codes_set(h, "forecastTime", step)
                    ec.codes_set_values(h, np.ascontiguousarray(v).ravel())
                    ec.codes_write(h, f)
                    ec.codes_release(h)
            os.replace(path + ".part", path)
            print(f"{path}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
