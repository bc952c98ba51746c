"""Map helpers: a local azimuthal equidistant frame, ellipses, GSHHG coastlines.

The frame is the spherical azimuthal equidistant projection about a centre
point (mean Earth radius 6371.0088 km): distances and azimuths from the
centre are those of great circles. sabat's landing statistics use the
ellipsoidal (WGS84) version of the same projection; the two differ by less
than 0.5 % of the distance from the centre, which is invisible on a map and
applies only to what is projected here (coastlines, the launch site); the
landing points, ellipses and grid are drawn from the file's own km values.
"""

import glob
import os

import numpy as np

EARTH_RADIUS_KM = 6371.0088  # IUGG mean radius
GSHHG_DIR = "/usr/share/gmt-gshhg"


def aeqd_forward(lat0, lon0, lat, lon):
    """(east, north) [km] of points (lat, lon) [deg] about (lat0, lon0)."""
    p0, l0 = np.radians(lat0), np.radians(lon0)
    p, lam = np.radians(np.asarray(lat, float)), np.radians(np.asarray(lon, float))
    dl = lam - l0
    cosc = np.clip(np.sin(p0) * np.sin(p) + np.cos(p0) * np.cos(p) * np.cos(dl), -1.0, 1.0)
    c = np.arccos(cosc)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(c > 1e-12, c / np.sin(c), 1.0)
    x = EARTH_RADIUS_KM * k * np.cos(p) * np.sin(dl)
    y = EARTH_RADIUS_KM * k * (np.cos(p0) * np.sin(p) - np.sin(p0) * np.cos(p) * np.cos(dl))
    return x, y


def aeqd_inverse(lat0, lon0, x, y):
    """(lat, lon) [deg] of frame points (east, north) [km] about (lat0, lon0)."""
    p0, l0 = np.radians(lat0), np.radians(lon0)
    x, y = np.asarray(x, float), np.asarray(y, float)
    rho = np.hypot(x, y)
    c = rho / EARTH_RADIUS_KM
    with np.errstate(invalid="ignore", divide="ignore"):
        lat = np.arcsin(np.clip(np.cos(c) * np.sin(p0) + np.where(rho > 0, y * np.sin(c) * np.cos(p0) / rho, 0.0), -1, 1))
        lon = l0 + np.arctan2(x * np.sin(c), rho * np.cos(p0) * np.cos(c) - y * np.sin(p0) * np.sin(c))
    lon = (np.degrees(lon) + 180.0) % 360.0 - 180.0
    return np.degrees(lat), lon


def ellipse_xy(semi_major_km, semi_minor_km, azimuth_deg, n=181):
    """Closed outline (east, north) [km] of an ellipse centred at 0 whose major
    axis points at ``azimuth_deg`` clockwise from north."""
    th = np.linspace(0.0, 2.0 * np.pi, n)
    az = np.radians(azimuth_deg)
    u = np.array([np.sin(az), np.cos(az)])   # major axis (east, north)
    v = np.array([np.cos(az), -np.sin(az)])  # minor axis
    pts = (semi_major_km * np.cos(th))[:, None] * u + (semi_minor_km * np.sin(th))[:, None] * v
    return pts[:, 0], pts[:, 1]


def gshhg_file(extent_km):
    """The GSHHG binned shoreline file for a map ``extent_km`` wide, or None
    when Debian's gmt-gshhg is not installed. Finer data for smaller maps."""
    prefer = ["i", "l", "c"] if extent_km < 600 else (["l", "i", "c"] if extent_km < 5000 else ["c", "l", "i"])
    for res in prefer:
        path = os.path.join(GSHHG_DIR, f"binned_GSHHS_{res}.nc")
        if os.path.exists(path):
            return path
    found = sorted(glob.glob(os.path.join(GSHHG_DIR, "binned_GSHHS_*.nc")))
    return found[0] if found else None


def gshhg_segments(path, lat_min, lat_max, lon_min, lon_max, max_level=2):
    """Shoreline pieces of the GSHHG binned file ``path`` in a lon/lat box.

    Returns a list of (level, lat array, lon array); level 1 is the coast of
    the sea, 2 lake shores. The file is netCDF-4 (HDF5): bins of
    Bin_size_in_minutes, numbered row by row from the north-west; each bin
    holds segments of points stored as 16-bit offsets from the bin's
    south-west corner in units of bin size / 65535.
    """
    import h5py

    out = []
    with h5py.File(path, "r") as f:
        bin_deg = float(f["Bin_size_in_minutes"][0]) / 60.0
        nx = int(f["N_bins_in_360_longitude_range"][0])
        first_seg = f["Id_of_first_segment_in_a_bin"][:]
        n_seg = f["N_segments_in_a_bin"][:]
        info = f["Embedded_npts_levels_exit_entry_for_a_segment"]
        first_pt = f["Id_of_first_point_in_a_segment"]
        dx_all = f["Relative_longitude_from_SW_corner_of_bin"]
        dy_all = f["Relative_latitude_from_SW_corner_of_bin"]
        for b in range(len(first_seg)):
            lon_w = (b % nx) * bin_deg
            lat_s = 90.0 - (b // nx + 1) * bin_deg
            if lat_s > lat_max or lat_s + bin_deg < lat_min:
                continue
            # Longitude overlap on the circle.
            lw = (lon_w - lon_min) % 360.0
            if not (lw <= (lon_max - lon_min) or lw + bin_deg >= 360.0):
                continue
            s0, ns = int(first_seg[b]), int(n_seg[b])
            if ns == 0:
                continue
            seg_info = info[s0:s0 + ns]
            seg_first = first_pt[s0:s0 + ns]
            for si, p0 in zip(seg_info, seg_first):
                npts = int(si) >> 9
                level = (int(si) >> 6) & 7
                if level > max_level or npts < 2:
                    continue
                p0 = int(p0)
                dx = dx_all[p0:p0 + npts].view(np.uint16).astype(float)
                dy = dy_all[p0:p0 + npts].view(np.uint16).astype(float)
                lon = lon_w + dx * bin_deg / 65535.0
                lat = lat_s + dy * bin_deg / 65535.0
                out.append((level, lat, (lon + 180.0) % 360.0 - 180.0))
    return out


def nice_scale_km(width_km):
    """A round scale-bar length near a fifth of the map width."""
    target = width_km / 5.0
    if target <= 0:
        return 1.0
    mag = 10.0 ** np.floor(np.log10(target))
    for m in (5.0, 2.0, 1.0):
        if m * mag <= target:
            return m * mag
    return mag


def _clean_level(level):
    """GSHHG levels as sabat's land/sea test reads them (src/geo/gshhg.cpp):
    Antarctica's ice front (5) and grounding line (6) are the coast (1)."""
    return np.where((level == 5) | (level == 6), 1, level)


def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def gshhg_levels(path, lat, lon):
    """GSHHG level of each point (0 sea, 1 land, 2 lake, 3 island in a lake,
    4 pond), by the rule of sabat's land/sea test (src/geo/gshhg.cpp,
    Shoreline::level): from each corner of the point's bin, whose level the
    file stores, walk to the point and apply every shoreline crossed in
    order; the four corners vote. Vectorised over the points of each bin."""
    import h5py

    lat = np.clip(np.asarray(lat, float), -90.0, 90.0)
    lon = np.asarray(lon, float) % 360.0
    out = np.zeros(lat.shape, dtype=int)
    with h5py.File(path, "r") as f:
        bin_deg = float(f["Bin_size_in_minutes"][0]) / 60.0
        nx = int(f["N_bins_in_360_longitude_range"][0])
        ny = int(f["N_bins_in_180_degree_latitude_range"][0])
        col = np.clip(np.floor(lon / bin_deg).astype(np.int64), 0, nx - 1)
        row = np.clip(np.floor((90.0 - lat) / bin_deg).astype(np.int64), 0, ny - 1)
        bins = row * nx + col
        px = np.clip((lon - col * bin_deg) / bin_deg, 0.0, 1.0) * 65535.0
        py = np.clip((lat - (90.0 - (row + 1) * bin_deg)) / bin_deg, 0.0, 1.0) * 65535.0
        nodes_all = f["Embedded_node_levels_in_a_bin"]
        first_seg_all = f["Id_of_first_segment_in_a_bin"]
        n_seg_all = f["N_segments_in_a_bin"]
        info_all = f["Embedded_npts_levels_exit_entry_for_a_segment"]
        first_pt_all = f["Id_of_first_point_in_a_segment"]
        dx_all = f["Relative_longitude_from_SW_corner_of_bin"]
        dy_all = f["Relative_latitude_from_SW_corner_of_bin"]
        for b in np.unique(bins):
            sel = np.flatnonzero(bins == b)
            node = int(nodes_all[b]) % 65536
            ns = int(n_seg_all[b])
            if ns == 0:
                out.flat[sel] = _clean_level(np.array((node >> 9) & 7))
                continue
            s0 = int(first_seg_all[b])
            ax_, ay_, bx_, by_, lev = [], [], [], [], []
            for si, p0 in zip(info_all[s0:s0 + ns], first_pt_all[s0:s0 + ns]):
                si, p0 = int(si), int(p0)
                npts, level, closed = si >> 9, (si >> 6) & 7, ((si >> 3) & 7) == 4
                if level == 6 or npts < 2:
                    continue
                x = dx_all[p0:p0 + npts].view(np.uint16).astype(float)
                y = dy_all[p0:p0 + npts].view(np.uint16).astype(float)
                if closed:
                    x, y = np.append(x, x[0]), np.append(y, y[0])
                ax_.append(x[:-1]); ay_.append(y[:-1]); bx_.append(x[1:]); by_.append(y[1:])
                lev.append(np.full(len(x) - 1, int(_clean_level(np.array(level)))))
            if not ax_:
                out.flat[sel] = _clean_level(np.array((node >> 9) & 7))
                continue
            ea, eb = np.concatenate(ax_), np.concatenate(ay_)
            ec, ed = np.concatenate(bx_), np.concatenate(by_)
            el = np.concatenate(lev)
            qx, qy = px.flat[sel][:, None], py.flat[sel][:, None]
            votes = []
            for corner in range(4):
                level0 = int(_clean_level(np.array((node >> (9 - 3 * corner)) & 7)))
                cx = 65535.0 if corner in (1, 2) else 0.0
                cy = 65535.0 if corner >= 2 else 0.0
                a_left = _orient(cx, cy, qx, qy, ea, eb) >= 0.0
                b_left = _orient(cx, cy, qx, qy, ec, ed) >= 0.0
                oc = _orient(ea, eb, ec, ed, cx, cy)  # per edge
                op = _orient(ea, eb, ec, ed, qx, qy)  # per point and edge
                cross = (a_left != b_left) & ((oc > 0.0) != (op > 0.0)) & (oc != 0.0)
                with np.errstate(invalid="ignore", divide="ignore"):
                    t = np.where(cross, oc / (oc - op), np.inf)
                order = np.argsort(t, axis=1)
                level = np.full(len(sel), level0)
                n_cross = cross.sum(axis=1)
                for k in range(int(n_cross.max()) if n_cross.size else 0):
                    s = el[order[:, k]]
                    active = k < n_cross
                    level = np.where(active, np.where(level >= s, s - 1, s), level)
                votes.append(level)
            votes = np.array(votes)  # corner, point
            counts = np.array([(votes == v).sum(axis=0) for v in votes])
            best = votes[0].copy()
            best_count = counts[0].copy()
            for c in range(1, 4):
                better = counts[c] > best_count
                best = np.where(better, votes[c], best)
                best_count = np.where(better, counts[c], best_count)
            out.flat[sel] = best
    return out


def nice_step_deg(span_deg, lines=5):
    """A round graticule step giving about ``lines`` lines over ``span_deg``."""
    for step in (0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0, 15.0, 20.0, 30.0, 45.0):
        if span_deg / step <= lines:
            return step
    return 90.0


def format_lat(v):
    return f"{abs(v):g}°{'N' if v >= 0 else 'S'}"


def format_lon(v):
    v = (v + 180.0) % 360.0 - 180.0
    return f"{abs(v):g}°{'E' if v >= 0 else 'W'}"
