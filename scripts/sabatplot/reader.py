"""Opening sabat HDF5 outputs with their type and format version checked.

Every user-facing problem with an input file (missing, not HDF5, not a sabat
file, the wrong kind of sabat file, an unsupported format version, a missing
group or dataset) raises ``SabatFileError`` with one message that says what
was found and what was expected; the command line prints it and exits with
code 2.
"""

import json
import os

import h5py
import numpy as np

#: Format version sabat writes now, per file type (docs/output-*.md).
CURRENT_VERSION = 3

#: Format versions this reader understands, per file type: the current one
#: and the previous ones (version 2: no coordinate variables, a window file with a
#: group per candidate; version 1: no dimension scales, no /launch_site, the
#: configuration echo under other names).
SUPPORTED_VERSIONS = {
    "sabat-flight": (1, 2, 3),
    "sabat-ensemble": (1, 2, 3),
    "sabat-window": (1, 2, 3),
}

#: What each file type is written by (for messages).
WRITTEN_BY = {
    "sabat-flight": "sabat fly FLIGHT.toml -o FILE.h5",
    "sabat-ensemble": "sabat ensemble ENSEMBLE.toml -o FILE.h5",
    "sabat-window": "sabat window WINDOW.toml -o FILE.h5",
}


class SabatFileError(Exception):
    """A problem with an input file that the user can fix."""


def _text(value):
    """An HDF5 attribute or string-dataset element as a Python str."""
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value[()])
    return str(value)


class SabatFile:
    """A checked, read-only sabat output file.

    ``path`` the file; ``file_type`` the expected ``file_type`` attribute (or
    a tuple of accepted types). Use as a context manager or call close().
    """

    def __init__(self, path, file_type):
        self.path = str(path)
        accepted = (file_type,) if isinstance(file_type, str) else tuple(file_type)
        expected = " or ".join(f"'{t}'" for t in accepted)
        if not os.path.exists(self.path):
            raise SabatFileError(f"{self.path}: no such file (expected a {expected} HDF5 file)")
        if not h5py.is_hdf5(self.path):
            raise SabatFileError(
                f"{self.path}: not an HDF5 file (expected a {expected} file, written by "
                f"'{WRITTEN_BY.get(accepted[0], 'sabat')}')")
        try:
            self.h5 = h5py.File(self.path, "r")
        except OSError as e:
            raise SabatFileError(f"{self.path}: cannot open as HDF5 ({e})") from None
        try:
            self._check(accepted, expected)
        except SabatFileError:
            self.h5.close()
            raise

    def _check(self, accepted, expected):
        attrs = self.h5.attrs
        if "file_type" not in attrs:
            raise SabatFileError(
                f"{self.path}: not a sabat output (no root attribute 'file_type'; expected "
                f"file_type = {expected})")
        found = _text(attrs["file_type"])
        if found not in accepted:
            hint = {"sabat-flight": "; plot it with 'sabat-plot flight' or 'compare'",
                    "sabat-ensemble": "; plot it with 'sabat-plot bands', 'landing' or 'sensitivity'",
                    "sabat-window": "; plot it with 'sabat-plot window'",
                    }.get(found, "")
            raise SabatFileError(
                f"{self.path}: file_type is '{found}', expected {expected}{hint}")
        self.file_type = found
        if "format_version" not in attrs:
            raise SabatFileError(f"{self.path}: no root attribute 'format_version'")
        try:
            version = int(np.asarray(attrs["format_version"]).reshape(-1)[0])
        except (TypeError, ValueError):
            raise SabatFileError(
                f"{self.path}: format_version is '{attrs['format_version']}', expected an "
                "integer") from None
        supported = SUPPORTED_VERSIONS[found]
        if version not in supported:
            age = "an older" if version < min(supported) else "a newer"
            listed = ", ".join(str(v) for v in supported[:-1]) + f" and {supported[-1]}"
            raise SabatFileError(
                f"{self.path}: {found} format version {version} is {age} format than this "
                f"sabat-plot reads (versions {listed}); re-create the file with this sabat "
                f"('{WRITTEN_BY[found]}')")
        self.format_version = version

    def close(self):
        """Closes the HDF5 file."""
        self.h5.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- access with clear errors -------------------------------------------------
    def has(self, path):
        """Whether the object exists."""
        return path in self.h5

    def group(self, name):
        """The group ``name``; SabatFileError when missing."""
        if name not in self.h5 or not isinstance(self.h5[name], h5py.Group):
            raise SabatFileError(
                f"{self.path}: {self.file_type} file has no group '/{name.lstrip('/')}' "
                "(the file is incomplete or was not written by sabat)")
        return self.h5[name]

    def dataset(self, path):
        """The dataset at ``path`` as a numpy array (floats as float64)."""
        if path not in self.h5 or not isinstance(self.h5[path], h5py.Dataset):
            raise SabatFileError(
                f"{self.path}: {self.file_type} file has no dataset '/{path.lstrip('/')}'")
        ds = self.h5[path]
        data = ds[()]
        if ds.dtype.kind in "SOU":
            if np.ndim(data) == 0:
                return _text(data)
            return np.array([_text(v) for v in np.ravel(data)], dtype=object).reshape(np.shape(data))
        if ds.dtype.kind == "f":
            return np.asarray(data, dtype=np.float64)
        return np.asarray(data)

    def units(self, path):
        """The 'units' attribute of a dataset ('' when absent)."""
        if path in self.h5 and "units" in self.h5[path].attrs:
            return _text(self.h5[path].attrs["units"])
        return ""

    def attr(self, name, obj="/", default=None):
        """An attribute as str / number; ``default`` when missing."""
        if obj not in self.h5 or name not in self.h5[obj].attrs:
            return default
        value = self.h5[obj].attrs[name]
        if isinstance(value, (bytes, str)) or (isinstance(value, np.ndarray) and value.dtype.kind in "SOU"):
            return _text(value)
        arr = np.asarray(value)
        return arr.item() if arr.size == 1 else arr

    def json_attr(self, name, obj="/"):
        """A JSON-valued attribute parsed, or None."""
        text = self.attr(name, obj)
        if text is None:
            return None
        try:
            return json.loads(text)
        except json.JSONDecodeError:
            return None

    def _toml(self, name):
        text = self.attr(name)
        if not text:
            return {}
        try:
            import tomllib
            return tomllib.loads(text)
        except Exception:  # noqa: BLE001 - the configuration is only used for labels
            return {}

    def config(self):
        """The flight configuration as a dict ({} if unreadable): root attribute
        config_toml of a flight file (flight_config_toml of an ensemble or
        window file; flight_config in format version 1)."""
        if self.file_type == "sabat-flight":
            return self._toml("config_toml")
        return self._toml("flight_config_toml" if self.format_version >= 2 else "flight_config")

    def launch_site(self):
        """(latitude_deg, longitude_deg, elevation_m) of the launch site, or None.

        Format 2 stores it as data (/launch_site); a version-1 file only in
        its echoed flight configuration, which is read for those files alone.
        """
        if self.has("launch_site/latitude_deg"):
            try:
                vals = [float(self.dataset(f"launch_site/{k}"))
                        for k in ("latitude_deg", "longitude_deg", "elevation_m")]
            except (TypeError, ValueError):
                return None
            return tuple(vals) if all(np.isfinite(vals[:2])) else None
        launch = self.config().get("launch", {})
        try:
            return (float(launch["latitude_deg"]), float(launch["longitude_deg"]),
                    float(launch.get("elevation_m", 0.0)))
        except (KeyError, TypeError, ValueError):
            return None

    def member_fields(self, group="members"):
        """The per-member summary datasets of a members group, as the file
        lists them: {name: {"units": ..., "long_name": ...}} in file order.

        Format 2 writes the list as the group attributes fields, field_units
        and field_long_names (the C++ field table); for version 1 the float
        datasets of the group with a units attribute are taken.
        """
        g = self.group(group)
        names = g.attrs.get("fields")
        if names is not None:
            units = g.attrs.get("field_units", [""] * len(names))
            longs = g.attrs.get("field_long_names", [""] * len(names))
            return {_text(n): {"units": _text(u), "long_name": _text(ln)}
                    for n, u, ln in zip(names, units, longs)}
        out = {}
        for name in sorted(g):
            ds = g[name]
            if isinstance(ds, h5py.Dataset) and ds.ndim == 1 and ds.dtype.kind == "f":
                out[name] = {"units": self.units(f"{group}/{name}"),
                             "long_name": _text(ds.attrs.get("description", ""))}
        return out

    def datasets(self, group):
        """Every dataset of a group as the file describes it, in name order:
        {name: {"units": ..., "long_name": ..., "shape": (...)}}.

        The writer's tables (include/sabat/ensemble/schema.hpp,
        include/sabat/flight/datasets.hpp) give every dataset its units and
        long_name attributes, so a column added there appears here without
        an edit to this package. Format 1 wrote long_name as description.
        """
        g = self.group(group)
        out = {}
        for name in sorted(g):
            ds = g[name]
            if not isinstance(ds, h5py.Dataset):
                continue
            long_name = ds.attrs.get("long_name", ds.attrs.get("description", ""))
            out[name] = {"units": self.units(f"{group}/{name}"), "long_name": _text(long_name),
                         "shape": tuple(ds.shape)}
        return out

    def grid_series(self, group="timeseries"):
        """The time-grid statistics of a /timeseries group, found from its
        datasets: {quantity: {"units": ..., "long_name": ..., "statistics":
        {statistic: dataset}}}, one quantity per ``<quantity>_mean`` dataset
        (``altitude``, ``altitude_all``, ``v_up``, ...; the long_name is the
        part of the mean's long_name before ": "), its statistics the
        ``<quantity>_<statistic>`` datasets (``mean``, ``std``, ``min``,
        ``percentiles``, ``percentiles_mcse``, ...) that belong to no longer
        quantity. ``group`` is "timeseries" in ensemble and window files.
        """
        table = self.datasets(group)
        quantities = sorted((n[:-len("_mean")] for n in table if n.endswith("_mean")),
                            key=len, reverse=True)
        out = {}
        for q in quantities:
            stats = {}
            for name in table:
                if not name.startswith(q + "_") or name.endswith("_mean") and name != q + "_mean":
                    continue
                # A longer quantity (altitude_all of altitude) owns its own datasets.
                if any(o != q and o.startswith(q + "_") and name.startswith(o + "_")
                       for o in quantities):
                    continue
                stats[name[len(q) + 1:]] = name
            mean = table[q + "_mean"]
            out[q] = {"units": mean["units"], "long_name": mean["long_name"].split(": ")[0],
                      "statistics": dict(sorted(stats.items()))}
        return dict(sorted(out.items()))


def open_flight(path):
    """Opens a flight file and checks its groups."""
    f = SabatFile(path, "sabat-flight")
    try:
        for g in ("trajectory", "events", "summary"):
            f.group(g)
    except SabatFileError:
        f.close()
        raise
    return f
