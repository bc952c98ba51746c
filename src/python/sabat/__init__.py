"""sabat from Python: run flights, ensembles and launch windows, get xarray
Datasets (docs/python.md).

    import sabat
    res = sabat.run_ensemble("ensembles/gfs-2011-01-15-ensemble.toml", members=200)
    res["landing"]                 # an xarray.Dataset per HDF5 group
    res.summary["n_kept"], res.path, res.report

The runs are the library's (include/sabat/sabat.hpp), the same as the
executable's: the same file, overrides and seed give bitwise the same
arrays as `sabat ensemble FILE --members N --seed S`. The GIL is released
while the flights run. Bad input raises InputError (a ValueError) with the
executable's message (file, key, value, bound); a run that could not complete
raises RunError (a RuntimeError).
"""

import json
import os
import shutil
import tempfile
import warnings

from . import _sabat

__all__ = [
    "run_flight",
    "run_ensemble",
    "run_window",
    "open_groups",
    "Result",
    "InputError",
    "RunError",
    "FailedRun",
    "__version__",
]

__version__ = _sabat.version
git_describe = _sabat.git_describe
InputError = _sabat.InputError
RunError = _sabat.RunError


class FailedRun(UserWarning):
    """Warned when a run completed but failed (too many failed members, a
    numerical failure): the executable's exit code 1. Its results are still
    returned (Result.status == "failed", Result.message says why)."""


class Result(dict):
    """The datasets of a run's HDF5 file, one xarray.Dataset per group
    ("timeseries", "landing", "members", "distributions/float_altitude_m",
    ...), with the run's facts as attributes:

    path     the HDF5 file (None when the run wrote a temporary one, removed
             after loading)
    status   "ok" or "failed" (the executable's exit code 0 or 1)
    message  why it failed ("" when ok)
    report   the text the executable prints (ensemble report, window table)
    summary  the summary dict of `--summary-json` (ensembles, flights)
    warnings the run's warnings (also issued as Python warnings)
    attrs    the file's root attributes (config, seed, version, ...)
    """

    path = None
    status = "ok"
    message = ""
    report = ""
    summary = None
    warnings = ()
    attrs = None

    def __repr__(self):
        where = self.path or "(in memory)"
        return (f"<sabat.Result {self.status} {where}: groups {', '.join(self)}>")


def _decode(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    return v


def open_groups(path, load=False):
    """Every group of a sabat HDF5 file that holds datasets, as a dict
    {group path: xarray.Dataset} (root attributes in the dict's `attrs`
    when it is a Result). load=True reads every value into memory and closes
    the file; otherwise the values are read when used."""
    import h5py
    import xarray as xr

    names = []
    with h5py.File(path, "r") as f:
        root_attrs = {k: _decode(v) for k, v in f.attrs.items()}

        def visit(name, obj):
            if isinstance(obj, h5py.Group) and any(
                isinstance(c, h5py.Dataset) for c in obj.values()
            ):
                names.append(name)

        if any(isinstance(c, h5py.Dataset) for c in f.values()):
            names.append("/")
        f.visititems(visit)
    out = Result()
    out.attrs = root_attrs
    # The file opened once (h5netcdf walks the whole file on opening, so an
    # open per group would walk it once per group), each group a store on it.
    import h5netcdf

    h5 = h5netcdf.File(path, "r", phony_dims="sort")
    try:
        with warnings.catch_warnings():
            # NaN times (a member that never landed) decode to NaT with
            # numpy's cast warning: expected, not the user's concern.
            warnings.filterwarnings("ignore", "invalid value encountered in cast", RuntimeWarning)
            for name in names:
                store = xr.backends.H5NetCDFStore(h5 if name == "/" else h5[name])
                ds = xr.open_dataset(store)
                if load:
                    ds = ds.load()
                out[name.strip("/") or "/"] = ds
    finally:
        if load:
            h5.close()
    return out


def _fill(result, raw):
    result.status = raw["status"]
    result.message = raw.get("message", "")
    result.report = raw.get("report", "")
    if raw.get("summary_json"):
        result.summary = json.loads(raw["summary_json"])
    result.warnings = tuple(raw.get("warnings", ()))
    # stacklevel 4: the caller of run_*(), through _run and _fill.
    for w in result.warnings:
        warnings.warn(w, stacklevel=4)
    if result.status != "ok":
        warnings.warn(f"the run failed: {result.message}", FailedRun, stacklevel=4)
    return result


def _run(native, file, output, kind, *args, **kw):
    """Runs into OUTPUT (or a temporary file loaded into memory and removed)."""
    file = os.fspath(file)
    if output is None:
        tmp = tempfile.mkdtemp(prefix="sabat-")
        try:
            path = os.path.join(tmp, f"{kind}.h5")
            raw = native(file, path, *args, **kw)
            result = open_groups(path, load=True)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        result.path = None
    else:
        path = os.fspath(output)
        raw = native(file, path, *args, **kw)
        result = open_groups(path)
        result.path = path
    return _fill(result, raw)


def _overrides(members=None, seed=None, threads=None, reference=False):
    o = _sabat.Overrides()
    for name, v in (("members", members), ("seed", seed), ("threads", threads)):
        if v is not None:
            if isinstance(v, bool) or not isinstance(v, int):
                raise InputError(f"{name} = {v!r}: must be an integer")
            setattr(o, name, v)
    o.reference = bool(reference)
    return o


def run_flight(file, output=None, csv=None):
    """Flies a flight file (docs/flight-file.md). Returns a Result: the
    groups of the flight's HDF5 file (docs/output-flight.md), `summary` the
    summary scalars. output: keep the HDF5 file there (default: none kept);
    csv: also write the trajectory as CSV."""
    csv = None if csv is None else os.fspath(csv)
    return _run(_sabat.run_flight, file, output, "flight", csv)


def run_ensemble(file, members=None, seed=None, threads=None, output=None, reference=False,
                 progress=None):
    """Runs an ensemble file (docs/ensemble-file.md). Returns a Result: the
    groups of the ensemble's HDF5 file (docs/output-ensemble.md).

    members, seed, threads: override the file's (as --members, --seed,
    --threads; threads default: all cores). output: keep the HDF5 file there
    (the datasets are then read from it when used); default: a temporary
    file, loaded into memory and removed. reference: the reference
    integration (--reference). progress: a callable progress(done, total),
    called about twice a second while the members fly."""
    o = _overrides(members, seed, threads, reference)
    return _run(_sabat.run_ensemble, file, output, "ensemble", o, progress)


def run_window(file, members=None, threads=None, output=None, csv=None, progress=None):
    """Runs a window file (docs/window-file.md): every candidate launch
    time's ensemble. Returns a Result: the groups of the window's HDF5 file
    (docs/output-window.md), `report` the ranked table. members: per
    candidate (--members); csv: also write the CSV table; progress:
    progress(done, total) per candidate."""
    o = _overrides(members, None, threads)
    csv = None if csv is None else os.fspath(csv)
    return _run(_sabat.run_window, file, output, "window", o, csv, progress)
