"""Ensemble plots: confidence bands, landing map, parameter sensitivity."""

import numpy as np

from . import geo
from .reader import SabatFile, SabatFileError
from .style import CYCLE, OKABE_ITO, Plot, new_figure


def open_ensemble(path, *groups):
    """Opens an ensemble file and checks that ``groups`` exist."""
    f = SabatFile(path, "sabat-ensemble")
    try:
        for g in groups:
            f.group(g)
    except SabatFileError:
        f.close()
        raise
    return f


def _title(f):
    name = f.attr("name") or ""
    return name if name else f.path


def _kept_counts(f):
    n_kept = f.attr("n_kept")
    n_members = f.attr("n_members")
    if n_kept is None and f.has("members/kept"):
        n_kept = int(np.sum(f.dataset("members/kept")))
    if n_members is None and f.has("members/id"):
        n_members = len(f.dataset("members/id"))
    return int(n_kept if n_kept is not None else -1), int(n_members if n_members is not None else -1)


def _percentile_column(f, pcts, want):
    """Column of percentile ``want`` in /timeseries/*_percentiles."""
    idx = np.flatnonzero(np.isclose(pcts, want))
    if idx.size == 0:
        raise SabatFileError(
            f"{f.path}: /timeseries/percentiles has {list(pcts)}, the bands need {want} %")
    return int(idx[0])


def read_bands(f, what):
    """mean, std, p05, p95 of /timeseries/<what> (what = altitude | v_up)."""
    ts = "timeseries"
    t = f.dataset(f"{ts}/t_s")
    mean = f.dataset(f"{ts}/{what}_mean")
    std = f.dataset(f"{ts}/{what}_std")
    pct = f.dataset(f"{ts}/percentiles")
    pm = f.dataset(f"{ts}/{what}_percentiles")
    if pm.ndim != 2 or pm.shape != (len(t), len(pct)) or len(mean) != len(t) or len(std) != len(t):
        raise SabatFileError(f"{f.path}: /timeseries/{what}_* do not match /timeseries/t_s "
                             f"({len(t)} points) and percentiles ({len(pct)})")
    return {"mean": mean, "std": std,
            "p05": pm[:, _percentile_column(f, pct, 5.0)],
            "p95": pm[:, _percentile_column(f, pct, 95.0)]}


def plot_bands(path, members=20):
    """Altitude (top) and vertical speed (bottom) against time: mean, +-1 sigma
    band, 5-95 % band and up to ``members`` thin member tracks (when the file
    stores tracks). The kept-member count is in the title. Returns a Plot."""
    with open_ensemble(path, "timeseries") as f:
        t_h = f.dataset("timeseries/t_s") / 3600.0
        alt = read_bands(f, "altitude")
        vup = read_bands(f, "v_up")
        n_aloft = f.dataset("timeseries/n_aloft") if f.has("timeseries/n_aloft") else None
        n_kept, n_members = _kept_counts(f)
        title = _title(f)
        tracks = None
        if members > 0 and f.has("tracks/altitude_m"):
            tt = f.dataset("tracks/t_s") / 3600.0
            ta = f.dataset("tracks/altitude_m")
            kept = f.dataset("members/kept") if f.has("members/kept") else np.ones(ta.shape[0])
            rows = np.flatnonzero(kept > 0)[:members]
            tracks = (tt, ta[rows] / 1000.0, rows)
    data = {"time_h": t_h, "n_kept": n_kept, "n_members": n_members}
    fig, axs = new_figure(11, 9, 2, 1, sharex=True)
    for ax, key, d, scale, unit in ((axs[0], "altitude", alt, 1000.0, "altitude [km]"),
                                    (axs[1], "v_up", vup, 1.0, "vertical speed [m/s]")):
        mean = d["mean"] / scale
        lo1, hi1 = (d["mean"] - d["std"]) / scale, (d["mean"] + d["std"]) / scale
        p05, p95 = d["p05"] / scale, d["p95"] / scale
        ax.fill_between(t_h, p05, p95, color=OKABE_ITO["sky_blue"], alpha=0.35, lw=0,
                        label="5-95 %", gid=f"{key}_p05_p95")
        ax.fill_between(t_h, lo1, hi1, color=OKABE_ITO["blue"], alpha=0.35, lw=0,
                        label="mean ± 1σ", gid=f"{key}_1sigma")
        ax.plot(t_h, mean, color=OKABE_ITO["blue"], lw=2.0, label="mean", gid=f"{key}_mean")
        ax.set_ylabel(unit)
        data[f"{key}_mean"] = mean
        data[f"{key}_minus_1sigma"], data[f"{key}_plus_1sigma"] = lo1, hi1
        data[f"{key}_p05"], data[f"{key}_p95"] = p05, p95
    if tracks is not None:
        tt, ta, rows = tracks
        for k, row in enumerate(ta):
            axs[0].plot(tt, row, color=OKABE_ITO["black"], lw=0.5, alpha=0.35, zorder=1,
                        label="kept members" if k == 0 else None, gid="member_track")
        data["track_rows"] = rows
        data["track_altitude_km"] = ta
    axs[1].axhline(0.0, color="black", lw=0.6)
    axs[1].set_xlabel("time since launch [h]")
    axs[0].set_title("Altitude")
    axs[1].set_title("Vertical speed")
    axs[0].legend(loc="lower right")
    axs[1].legend(loc="upper right")
    if n_aloft is not None and len(n_aloft):
        data["n_aloft"] = n_aloft
    t_end = t_h[-1]
    if n_aloft is not None and np.any(n_aloft > 0):  # stop where the last member came down
        t_end = t_h[min(int(np.flatnonzero(n_aloft > 0)[-1]) + 1, len(t_h) - 1)]
    axs[0].set_xlim(t_h[0], t_end)
    fig.suptitle(f"{title}\n{n_kept} of {n_members} flights kept")
    return Plot(fig, data)


def _launch_site(f):
    """(lat, lon) of the launch site, or None (reader.SabatFile.launch_site)."""
    site = f.launch_site()
    return None if site is None else site[:2]


def plot_landing(path, coastlines=True, tracks=20):
    """Landing map in km about the mean landing point: probability grid as a
    heat map, landing points, 1/2/3-sigma ellipses, launch site, up to
    ``tracks`` member tracks (when the file stores them; 0: none), GSHHG
    coastlines (when installed), a scale bar. Returns a Plot."""
    with open_ensemble(path, "landing") as f:
        n = int(np.asarray(f.dataset("landing/n")).reshape(-1)[0])
        if n == 0:
            raise SabatFileError(f"{f.path}: no member ended on the ground (/landing/n = 0): "
                                 "there is no landing zone to map")
        lat0 = float(f.dataset("landing/mean_lat_deg"))
        lon0 = float(f.dataset("landing/mean_lon_deg"))
        east = f.dataset("landing/east_km")
        north = f.dataset("landing/north_km")
        ks = f.dataset("landing/ellipse_sigma")
        a = f.dataset("landing/ellipse_semi_major_km")
        b = f.dataset("landing/ellipse_semi_minor_km")
        az = f.dataset("landing/ellipse_azimuth_deg")
        ee = f.dataset("landing/grid_east_edges_km")
        ne = f.dataset("landing/grid_north_edges_km")
        prob = f.dataset("landing/probability")
        cep50 = float(f.dataset("landing/cep50_km")) if f.has("landing/cep50_km") else np.nan
        launch = _launch_site(f)
        title = _title(f)
        n_kept, n_members = _kept_counts(f)
        # Member tracks (when stored): up to `tracks` of them, thinly.
        track_lat = track_lon = None
        if tracks > 0 and f.has("tracks/lat_deg") and f.has("tracks/lon_deg"):
            track_lat = np.asarray(f.dataset("tracks/lat_deg"))[:tracks]
            track_lon = np.asarray(f.dataset("tracks/lon_deg"))[:tracks]
    if prob.shape != (len(ne) - 1, len(ee) - 1):
        raise SabatFileError(f"{path}: /landing/probability is {prob.shape}, the grid edges give "
                             f"{(len(ne) - 1, len(ee) - 1)}")
    fig, ax = new_figure(10, 9)
    data = {"east_km": east, "north_km": north, "probability": prob, "east_edges_km": ee,
            "north_edges_km": ne, "mean_lat_deg": lat0, "mean_lon_deg": lon0}
    shown = np.ma.masked_where(prob <= 0.0, prob)
    ax.grid(False)
    mesh = ax.pcolormesh(ee, ne, shown, cmap="cividis_r", shading="flat", alpha=0.85, zorder=1,
                         vmin=0.0, vmax=float(prob.max()))
    cb = fig.colorbar(mesh, ax=ax, shrink=0.7, pad=0.02)
    cb.set_label("probability per cell [1]")
    ax.grid(True, alpha=0.3)
    ax.plot(east, north, ls="none", marker="o", ms=3.5, color=OKABE_ITO["black"], alpha=0.7,
            label=f"landings ({n})", zorder=4)
    ring_colours = [OKABE_ITO["vermillion"], OKABE_ITO["orange"], OKABE_ITO["purple"]]
    ring_styles = ["-", "--", ":"]
    data["ellipses"] = []
    for i, (k, ai, bi, azi) in enumerate(zip(ks, a, b, az)):
        if not np.isfinite(ai) or not np.isfinite(bi):
            continue
        x, y = geo.ellipse_xy(ai, bi, azi)
        ax.plot(x, y, color=ring_colours[i % 3], ls=ring_styles[i % 3], lw=2.0,
                label=f"{k:g}σ ellipse ({ai:.0f} × {bi:.0f} km)", zorder=5)
        data["ellipses"].append((k, x, y))
    ax.plot([0], [0], marker="+", ms=14, mew=2, color=OKABE_ITO["vermillion"], ls="none",
            label=f"mean landing {lat0:.2f}°N {lon0:.2f}°E", zorder=6)
    xs = [east, ee]
    ys = [north, ne]
    data["track_count"] = 0
    if track_lat is not None:
        for k in range(track_lat.shape[0]):
            ok = np.isfinite(track_lat[k]) & np.isfinite(track_lon[k])
            if not ok.any():
                continue
            tx, ty = geo.aeqd_forward(lat0, lon0, track_lat[k][ok], track_lon[k][ok])
            ax.plot(tx, ty, color=OKABE_ITO["blue"], lw=0.6, alpha=0.5, zorder=2, gid="member_track",
                    label="member tracks" if data["track_count"] == 0 else None)
            xs.append(tx)
            ys.append(ty)
            data["track_count"] += 1
    if data["ellipses"]:
        xs.append(data["ellipses"][-1][1])
        ys.append(data["ellipses"][-1][2])
    if launch is not None:
        lx, ly = geo.aeqd_forward(lat0, lon0, launch[0], launch[1])
        ax.plot([lx], [ly], marker="^", ms=12, color=OKABE_ITO["green"], mec="black", ls="none",
                label=f"launch {launch[0]:.2f}°N {launch[1]:.2f}°E", zorder=6)
        data["launch_xy_km"] = (float(lx), float(ly))
        xs.append(np.atleast_1d(lx))
        ys.append(np.atleast_1d(ly))
    allx = np.concatenate([np.ravel(v) for v in xs])
    ally = np.concatenate([np.ravel(v) for v in ys])
    allx, ally = allx[np.isfinite(allx)], ally[np.isfinite(ally)]
    half = 0.55 * max(np.ptp(allx), np.ptp(ally), 20.0)
    cx, cy = 0.5 * (allx.min() + allx.max()), 0.5 * (ally.min() + ally.max())
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
    ax.set_aspect("equal")
    data["coastline_segments"] = 0
    if coastlines:
        data["coastline_segments"] = _draw_coast(ax, lat0, lon0, cx, cy, half)
    # Scale bar.
    length = geo.nice_scale_km(2 * half)
    x0, y0 = cx - 0.92 * half, cy - 0.9 * half
    ax.plot([x0, x0 + length], [y0, y0], color="black", lw=4, solid_capstyle="butt", zorder=7)
    ax.text(x0 + length / 2, y0 + 0.03 * half, f"{length:g} km", ha="center", va="bottom",
            fontsize=11, zorder=7, bbox=dict(facecolor="white", alpha=0.7, lw=0))
    data["scale_km"] = length
    ax.set_xlabel("east of the mean landing point [km]")
    ax.set_ylabel("north of the mean landing point [km]")
    ax.legend(loc="upper right", framealpha=0.9)
    sub = f"{n} landings of {n_members} flights ({n_kept} kept)"
    if np.isfinite(cep50):
        sub += f", CEP50 {cep50:.0f} km"
    ax.set_title(f"{title}: landing zone\n{sub}")
    return Plot(fig, data)


def _draw_coast(ax, lat0, lon0, cx, cy, half):
    """Draws GSHHG shorelines inside the view; returns how many segments."""
    path = geo.gshhg_file(2 * half)
    if path is None:
        ax.text(0.01, 0.01, "coastlines: install gmt-gshhg", transform=ax.transAxes, fontsize=8)
        return 0
    # Lon/lat box of the view (frame corners and edge midpoints, with a margin).
    gx = np.linspace(cx - half, cx + half, 9)
    gy = np.linspace(cy - half, cy + half, 9)
    X, Y = np.meshgrid(gx, gy)
    la, lo = geo.aeqd_inverse(lat0, lon0, X.ravel(), Y.ravel())
    lat_min, lat_max = max(la.min() - 1.0, -90.0), min(la.max() + 1.0, 90.0)
    dlo = ((lo - lon0 + 180.0) % 360.0) - 180.0
    if lat_max > 89.0 or lat_min < -89.0 or np.ptp(dlo) > 300.0:
        lon_min, lon_max = -180.0, 180.0
    else:
        lon_min, lon_max = lon0 + dlo.min() - 2.0, lon0 + dlo.max() + 2.0
    count = 0
    for level, lat, lon in geo.gshhg_segments(path, lat_min, lat_max, lon_min, lon_max):
        x, y = geo.aeqd_forward(lat0, lon0, lat, lon)
        ax.plot(x, y, color="#444444" if level == 1 else OKABE_ITO["sky_blue"],
                lw=0.9 if level == 1 else 0.6, zorder=3, gid="coastline")
        count += 1
    return count


PRETTY_OUTPUTS = {
    "float_altitude_m": "float altitude",
    "float_duration_s": "float duration",
    "landing_distance_km": "landing distance",
}


def plot_sensitivity(path):
    """Spearman rank correlation of each sampled parameter with each output
    (float altitude, float duration, landing distance) as an annotated heat
    map. Returns a Plot."""
    with open_ensemble(path, "sensitivity") as f:
        params = list(f.dataset("sensitivity/parameters"))
        outputs = list(f.dataset("sensitivity/outputs"))
        rho = f.dataset("sensitivity/spearman")
        npairs = f.dataset("sensitivity/n") if f.has("sensitivity/n") else None
        title = _title(f)
        n_kept, n_members = _kept_counts(f)
    if len(params) == 0:
        raise SabatFileError(f"{path}: the ensemble samples no parameters (/sensitivity/parameters "
                             "is empty): nothing to correlate")
    rho = np.asarray(rho).reshape(len(params), len(outputs))
    fig, ax = new_figure(3.0 + 1.8 * len(outputs), 2.2 + 0.45 * len(params))
    import matplotlib
    cmap = matplotlib.colormaps["RdBu_r"].copy()
    cmap.set_bad("#dddddd")  # no correlation (too few pairs or a constant output)
    im = ax.imshow(np.ma.masked_invalid(rho), cmap=cmap, vmin=-1.0, vmax=1.0, aspect="auto")
    ax.grid(False)
    ax.set_xticks(range(len(outputs)), [PRETTY_OUTPUTS.get(o, o) for o in outputs])
    ax.set_yticks(range(len(params)), params)
    for i in range(len(params)):
        for j in range(len(outputs)):
            v = rho[i, j]
            text = "n/a" if not np.isfinite(v) else f"{v:+.2f}"
            ax.text(j, i, text, ha="center", va="center", fontsize=10,
                    color="white" if np.isfinite(v) and abs(v) > 0.6 else "black")
    cb = fig.colorbar(im, ax=ax, shrink=0.9)
    cb.set_label("Spearman rank correlation ρ [1]")
    ax.set_xlabel("output")
    ax.set_ylabel("sampled parameter")
    ax.set_title(f"{title}\nsensitivity over {n_kept} kept of {n_members} flights")
    data = {"parameters": params, "outputs": outputs, "spearman": rho}
    if npairs is not None:
        data["n"] = np.asarray(npairs).reshape(rho.shape)
    return Plot(fig, data)
