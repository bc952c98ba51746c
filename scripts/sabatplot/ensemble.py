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
    """mean, std and the percentile columns (p05, p16, p50, p84, p95 where the
    file has them; p05 and p95 are required) of /timeseries/<what>
    (what = altitude | v_up), over every kept member where the file has
    them (format 3), else over the members aloft."""
    ts = "timeseries"
    # The quantities and their statistics as the file lists them (their
    # long_name and units attributes: SabatFile.grid_series).
    series = f.grid_series(ts)
    # Format 3 also has the statistics over every kept member, with landed
    # ones held on the ground (<what>_all_*): after a cut-down they never
    # show an altitude or a climb no member had. Older files: members aloft.
    if "percentiles" in series.get(f"{what}_all", {}).get("statistics", {}):
        what = f"{what}_all"
    stats = series.get(what, {}).get("statistics", {})
    missing = [s for s in ("mean", "std", "percentiles") if s not in stats]
    if missing:
        raise SabatFileError(
            f"{f.path}: /timeseries has no {', '.join(what + '_' + s for s in missing)} "
            f"(its quantities: {', '.join(series) or 'none'})")
    t = f.dataset(f"{ts}/t_s")
    mean = f.dataset(f"{ts}/{stats['mean']}")
    std = f.dataset(f"{ts}/{stats['std']}")
    pct = f.dataset(f"{ts}/percentiles")
    pm = f.dataset(f"{ts}/{stats['percentiles']}")
    if pm.ndim != 2 or pm.shape != (len(t), len(pct)) or len(mean) != len(t) or len(std) != len(t):
        raise SabatFileError(f"{f.path}: /timeseries/{what}_* do not match /timeseries/t_s "
                             f"({len(t)} points) and percentiles ({len(pct)})")
    out = {"mean": mean, "std": std,
           "p05": pm[:, _percentile_column(f, pct, 5.0)],
           "p95": pm[:, _percentile_column(f, pct, 95.0)]}
    for want in (16.0, 50.0, 84.0):
        idx = np.flatnonzero(np.isclose(pct, want))
        if idx.size:
            out[f"p{int(want):02d}"] = pm[:, int(idx[0])]
    return out


#: A member descends when it sinks faster than this [m/s] (a float settles
#: at a few cm/s, a parachute descends at 5-50 m/s).
DESCENT_SPEED_MPS = 2.0


def _descent_start(t_h, vup, alt):
    """Time [h] from which at least 5 % of the members aloft descend faster
    than DESCENT_SPEED_MPS after the median reached its highest altitude
    (the cut-downs or bursts begin), else None."""
    mid = alt.get("p50", alt["mean"])
    if not np.isfinite(mid).any():
        return None
    top = int(np.nanargmax(mid))
    sinking = np.flatnonzero((np.arange(len(t_h)) >= top) & (vup["p05"] < -DESCENT_SPEED_MPS))
    return float(t_h[sinking[0]]) if sinking.size else None


def plot_bands(path, members=20):
    """Altitude and vertical speed against time: median, 16-84 % and 5-95 %
    bands of /timeseries (percentiles: never beyond what some member
    reached), up to ``members`` thin member tracks (when the file stores
    tracks); when the file counts the members aloft and some come down, a
    third panel shows them, the time where fewer than all are aloft is shaded, and the ascent
    and float and the descent are labelled. The kept-member count is in the
    title. Returns a Plot."""
    with open_ensemble(path, "timeseries") as f:
        t_h = f.dataset("timeseries/t_s") / 3600.0
        alt = read_bands(f, "altitude")
        vup = read_bands(f, "v_up")
        n_aloft = f.dataset("timeseries/n_aloft") if f.has("timeseries/n_aloft") else None
        n_kept, n_members = _kept_counts(f)
        ceiling = None
        if f.has("members/ceiling_m"):
            c = np.asarray(f.dataset("members/ceiling_m"), float)
            kept = f.dataset("members/kept") if f.has("members/kept") else np.ones(len(c))
            c = c[(np.asarray(kept) > 0) & np.isfinite(c)]
            ceiling = float(c.max()) if c.size else None
        title = _title(f)
        tracks = None
        if members > 0 and f.has("tracks/altitude_m"):
            tt = f.dataset("tracks/t_s") / 3600.0
            ta = f.dataset("tracks/altitude_m")
            kept = f.dataset("members/kept") if f.has("members/kept") else np.ones(ta.shape[0])
            rows = np.flatnonzero(kept > 0)[:members]
            tracks = (tt, ta[rows] / 1000.0, rows)
    data = {"time_h": t_h, "n_kept": n_kept, "n_members": n_members, "max_ceiling_m": ceiling}
    # The members-aloft panel when some come down within the grid.
    counts = (n_aloft is not None and len(n_aloft) == len(t_h) and np.any(n_aloft > 0)
              and np.any(n_aloft[int(np.argmax(n_aloft)):] < np.max(n_aloft)))
    if counts:
        fig, axs = new_figure(11, 10, 3, 1, sharex=True,
                              gridspec_kw={"height_ratios": [3.0, 2.2, 1.0]})
    else:
        fig, axs = new_figure(11, 9, 2, 1, sharex=True)
    for ax, key, d, scale, unit in ((axs[0], "altitude", alt, 1000.0, "altitude [km]"),
                                    (axs[1], "v_up", vup, 1.0, "vertical speed [m/s]")):
        p05, p95 = d["p05"] / scale, d["p95"] / scale
        ax.fill_between(t_h, p05, p95, color=OKABE_ITO["sky_blue"], alpha=0.35, lw=0,
                        label="5-95 %", gid=f"{key}_p05_p95")
        data[f"{key}_p05"], data[f"{key}_p95"] = p05, p95
        if "p16" in d and "p84" in d:
            p16, p84 = d["p16"] / scale, d["p84"] / scale
            ax.fill_between(t_h, p16, p84, color=OKABE_ITO["blue"], alpha=0.35, lw=0,
                            label="16-84 %", gid=f"{key}_p16_p84")
            data[f"{key}_p16"], data[f"{key}_p84"] = p16, p84
        if "p50" in d:
            centre, name = d["p50"] / scale, "median"
        else:
            centre, name = d["mean"] / scale, "mean"
        ax.plot(t_h, centre, color=OKABE_ITO["blue"], lw=2.0, label=name, gid=f"{key}_centre")
        data[f"{key}_centre"] = centre
        data[f"{key}_centre_name"] = name
        data[f"{key}_mean"] = d["mean"] / scale
        ax.set_ylabel(unit)
    if tracks is not None:
        tt, ta, rows = tracks
        for k, row in enumerate(ta):
            axs[0].plot(tt, row, color=OKABE_ITO["black"], lw=0.5, alpha=0.35, zorder=1,
                        label="kept members" if k == 0 else None, gid="member_track")
        data["track_rows"] = rows
        data["track_altitude_km"] = ta
    if ceiling is not None:
        axs[0].axhline(ceiling / 1000.0, color=OKABE_ITO["vermillion"], lw=0.8, ls="--",
                       label=f"highest member {ceiling / 1000.0:.2f} km", gid="max_ceiling")
    axs[1].axhline(0.0, color="black", lw=0.6)
    axs[0].set_title("Altitude")
    axs[1].set_title("Vertical speed")
    t_end = t_h[-1]
    if counts:
        data["n_aloft"] = n_aloft
        full = int(np.max(n_aloft))
        ax = axs[2]
        ax.step(t_h, n_aloft, where="mid", color=OKABE_ITO["black"], lw=1.5, gid="n_aloft")
        ax.set_ylabel("members aloft")
        ax.set_ylim(0, max(full, 1) * 1.08)
        ax.set_title("Members aloft")
        # Where fewer than all are aloft: shaded on every panel.
        fewer = (n_aloft < full) & (t_h >= t_h[int(np.argmax(n_aloft))])
        if fewer.any():
            t_first = float(t_h[np.flatnonzero(fewer)[0]])
            data["fewer_aloft_from_h"] = t_first
            for a in axs:
                a.axvspan(t_first, t_h[-1], color="#999999", alpha=0.12, lw=0, zorder=0,
                          gid="fewer_aloft")
            axs[2].text(t_first, full * 0.5, f"fewer than all {full} aloft from {t_first:.2f} h  ",
                        ha="right", va="center", fontsize=9, gid="fewer_aloft_label")
        t_desc = _descent_start(t_h, vup, alt)
        data["descent_from_h"] = t_desc
        if np.any(n_aloft > 0):  # stop where the last member came down
            t_end = t_h[min(int(np.flatnonzero(n_aloft > 0)[-1]) + 1, len(t_h) - 1)]
        if t_desc is not None:
            for a in axs:
                a.axvline(t_desc, color=OKABE_ITO["vermillion"], lw=1.0, ls=":", zorder=1)
            top = axs[0].get_ylim()[1]
            axs[0].text(0.5 * (t_h[0] + t_desc), top, "ascent and float", ha="center", va="top",
                        fontsize=10, fontweight="bold", gid="phase_label")
            axs[0].text(0.5 * (t_desc + t_end), top, "descent", ha="center", va="top",
                        fontsize=10, fontweight="bold", gid="phase_label")
        axs[2].set_xlabel("time since launch [h]")
    else:
        axs[1].set_xlabel("time since launch [h]")
    axs[0].legend(loc="best", fontsize=8)
    axs[1].legend(loc="best", fontsize=8)
    axs[0].set_xlim(t_h[0], t_end)
    fig.suptitle(f"{title}\n{n_kept} of {n_members} flights kept")
    return Plot(fig, data)


def _launch_site(f):
    """(lat, lon) of the launch site, or None (reader.SabatFile.launch_site)."""
    site = f.launch_site()
    return None if site is None else site[:2]


LAND_COLOUR = "#ece3cf"   # land fill
SEA_COLOUR = "#e3eef7"    # sea (the axes' background)


def _square_view(xs, ys, margin=1.1, min_half=10.0):
    """(cx, cy, half): a square view about the points, ``margin`` times their extent."""
    allx = np.concatenate([np.ravel(v) for v in xs])
    ally = np.concatenate([np.ravel(v) for v in ys])
    ok = np.isfinite(allx) & np.isfinite(ally)
    allx, ally = allx[ok], ally[ok]
    half = 0.5 * margin * max(np.ptp(allx), np.ptp(ally), 2.0 * min_half)
    return 0.5 * (allx.min() + allx.max()), 0.5 * (ally.min() + ally.max()), half


def plot_landing(path, coastlines=True, tracks=20):
    """Landing map in km about the mean landing point: probability grid as a
    heat map, landing points, 1/2/3-sigma ellipses, launch site, up to
    ``tracks`` member tracks (when the file stores them; 0: none), GSHHG land
    and coastlines (when installed), a latitude/longitude graticule and a
    scale bar. The view fits the landings and their 3-sigma ellipse; when the
    tracks or the launch site reach more than 2.5 times farther, an inset
    shows the whole flight with the view framed. The legend is outside the
    map. Returns a Plot."""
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
    # The map and, right of it, a column for the legend (outside the data).
    fig, (ax, ax_legend) = new_figure(12, 9, 1, 2, gridspec_kw={"width_ratios": [3.0, 1.0]})
    ax_legend.axis("off")
    data = {"east_km": east, "north_km": north, "probability": prob, "east_edges_km": ee,
            "north_edges_km": ne, "mean_lat_deg": lat0, "mean_lon_deg": lon0}
    ax.grid(False)
    ax.set_facecolor(SEA_COLOUR if coastlines else "white")
    shown = np.ma.masked_where(prob <= 0.0, prob)
    mesh = ax.pcolormesh(ee, ne, shown, cmap="cividis_r", shading="flat", alpha=0.85, zorder=2,
                         vmin=0.0, vmax=float(prob.max()))
    cb = fig.colorbar(mesh, ax=ax, shrink=0.6, pad=0.01, location="bottom", aspect=40)
    cb.set_label("landing probability per cell [1]")
    ax.plot(east, north, ls="none", marker="o", ms=3.5, color=OKABE_ITO["black"], alpha=0.7,
            label=f"landings ({n})", zorder=5)
    ring_colours = [OKABE_ITO["vermillion"], OKABE_ITO["orange"], OKABE_ITO["purple"]]
    ring_styles = ["-", "--", ":"]
    data["ellipses"] = []
    for i, (k, ai, bi, azi) in enumerate(zip(ks, a, b, az)):
        if not np.isfinite(ai) or not np.isfinite(bi):
            continue
        x, y = geo.ellipse_xy(ai, bi, azi)
        ax.plot(x, y, color=ring_colours[i % 3], ls=ring_styles[i % 3], lw=2.0,
                label=f"{k:g}σ ellipse ({ai:.0f} × {bi:.0f} km)", zorder=6)
        data["ellipses"].append((k, x, y))
    ax.plot([0], [0], marker="+", ms=14, mew=2, color=OKABE_ITO["vermillion"], ls="none",
            label=f"mean landing {lat0:.2f}°N {lon0:.2f}°E", zorder=7)
    # The cluster (landings, outer ellipse, cells with landings) and the whole flight.
    occupied = np.argwhere(prob > 0.0)
    cx_cells = 0.5 * (ee[occupied[:, 1]] + ee[occupied[:, 1] + 1]) if occupied.size else np.array([0.0])
    cy_cells = 0.5 * (ne[occupied[:, 0]] + ne[occupied[:, 0] + 1]) if occupied.size else np.array([0.0])
    cl_x, cl_y = [east, cx_cells, [0.0]], [north, cy_cells, [0.0]]
    if data["ellipses"]:
        cl_x.append(data["ellipses"][-1][1])
        cl_y.append(data["ellipses"][-1][2])
    all_x, all_y = list(cl_x), list(cl_y)
    track_xy = []
    if track_lat is not None:
        for k in range(track_lat.shape[0]):
            ok = np.isfinite(track_lat[k]) & np.isfinite(track_lon[k])
            if ok.any():
                track_xy.append(geo.aeqd_forward(lat0, lon0, track_lat[k][ok], track_lon[k][ok]))
                all_x.append(track_xy[-1][0])
                all_y.append(track_xy[-1][1])
    launch_xy = None
    if launch is not None:
        launch_xy = tuple(float(v) for v in geo.aeqd_forward(lat0, lon0, launch[0], launch[1]))
        data["launch_xy_km"] = launch_xy
        all_x.append([launch_xy[0]])
        all_y.append([launch_xy[1]])
    cluster = _square_view(cl_x, cl_y, margin=1.25)
    whole = _square_view(all_x, all_y, margin=1.1)
    inset = whole[2] > 2.5 * cluster[2]
    view = cluster if inset else whole
    data["view"] = view
    data["inset"] = inset
    cx, cy, half = view
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
    ax.set_aspect("equal")
    data["track_count"] = _draw_tracks(ax, track_xy, lw=0.6)
    if launch_xy is not None:
        ax.plot([launch_xy[0]], [launch_xy[1]], marker="^", ms=12, color=OKABE_ITO["green"],
                mec="black", ls="none", label=f"launch {launch[0]:.2f}°N {launch[1]:.2f}°E",
                zorder=7)
    data["coastline_segments"] = data["land_cells"] = 0
    if coastlines:
        data["coastline_segments"], data["land_cells"] = _draw_land(ax, lat0, lon0, view, 150)
    data["graticule"] = _draw_graticule(ax, lat0, lon0, view)
    if inset:
        data["inset_axes"] = _draw_overview(ax_legend, lat0, lon0, whole, view, track_xy,
                                            launch_xy, east, north, coastlines)
    # Scale bar.
    length = geo.nice_scale_km(2 * half)
    x0 = cx + 0.92 * half - length  # lower right: the graticule labels are left and below
    y0 = cy - 0.9 * half
    ax.plot([x0, x0 + length], [y0, y0], color="black", lw=4, solid_capstyle="butt", zorder=8)
    ax.text(x0 + length / 2, y0 + 0.03 * half, f"{length:g} km", ha="center", va="bottom",
            fontsize=11, zorder=8, bbox=dict(facecolor="white", alpha=0.8, lw=0))
    data["scale_km"] = length
    ax.set_xlabel("east of the mean landing point [km]")
    ax.set_ylabel("north of the mean landing point [km]")
    handles, labels = ax.get_legend_handles_labels()
    if coastlines and data["land_cells"]:
        import matplotlib.patches as mpatches
        handles.append(mpatches.Patch(facecolor=LAND_COLOUR, edgecolor="#444444", lw=0.8))
        labels.append("land (GSHHG)")
    data["legend"] = ax_legend.legend(handles, labels, loc="upper left", borderaxespad=0.0,
                                      framealpha=0.95)
    sub = f"{n} landings of {n_members} flights ({n_kept} kept)"
    if np.isfinite(cep50):
        sub += f", CEP50 {cep50:.0f} km"
    ax.set_title(f"{title}: landing zone\n{sub}")
    return Plot(fig, data)


def _draw_tracks(ax, track_xy, lw, label=True):
    for k, (tx, ty) in enumerate(track_xy):
        ax.plot(tx, ty, color=OKABE_ITO["blue"], lw=lw, alpha=0.5, zorder=3, gid="member_track",
                label="member tracks" if (k == 0 and label) else None)
    return len(track_xy)


def _draw_overview(ax, lat0, lon0, whole, view, track_xy, launch_xy, east, north, coastlines):
    """An overview map with the whole flight and the main view framed, in the
    lower part of ``ax`` (the legend's column: it covers none of the map)."""
    ins = ax.inset_axes([0.0, 0.02, 1.0, 0.5])
    ins.set_facecolor(SEA_COLOUR if coastlines else "white")
    cx, cy, half = whole
    ins.set_xlim(cx - half, cx + half)
    ins.set_ylim(cy - half, cy + half)
    ins.set_aspect("equal")
    ins.set_xticks([])
    ins.set_yticks([])
    ins.grid(False)
    if coastlines:
        _draw_land(ins, lat0, lon0, whole, 70)
    _draw_graticule(ins, lat0, lon0, whole, labels=False)
    _draw_tracks(ins, track_xy, lw=0.5, label=False)
    ins.plot(east, north, ls="none", marker="o", ms=1.5, color=OKABE_ITO["black"], zorder=5)
    if launch_xy is not None:
        ins.plot([launch_xy[0]], [launch_xy[1]], marker="^", ms=7, color=OKABE_ITO["green"],
                 mec="black", ls="none", zorder=6)
    vx, vy, vh = view
    import matplotlib.patches as mpatches
    ins.add_patch(mpatches.Rectangle((vx - vh, vy - vh), 2 * vh, 2 * vh, fill=False,
                                     ec=OKABE_ITO["vermillion"], lw=1.5, zorder=7, gid="view_frame"))
    ins.set_title(f"whole flight ({2 * half:.0f} km across);\nframe: the map", fontsize=9)
    for spine in ins.spines.values():
        spine.set_edgecolor("black")
    return ins


def _box(view):
    """(cx, cy, half_x, half_y) of a view (cx, cy, half) or (cx, cy, half_x, half_y)."""
    if len(view) == 3:
        return view[0], view[1], view[2], view[2]
    return tuple(view)


def _view_lonlat_box(lat0, lon0, view):
    """(lat_min, lat_max, lon_min, lon_max) around a view (with a margin)."""
    cx, cy, hx, hy = _box(view)
    gx = np.linspace(cx - hx, cx + hx, 15)
    gy = np.linspace(cy - hy, cy + hy, 15)
    X, Y = np.meshgrid(gx, gy)
    la, lo = geo.aeqd_inverse(lat0, lon0, X.ravel(), Y.ravel())
    lat_min, lat_max = max(la.min() - 0.5, -90.0), min(la.max() + 0.5, 90.0)
    dlo = ((lo - lon0 + 180.0) % 360.0) - 180.0
    if lat_max > 89.0 or lat_min < -89.0 or np.ptp(dlo) > 300.0:
        return lat_min, lat_max, -180.0, 180.0
    return lat_min, lat_max, lon0 + dlo.min() - 1.0, lon0 + dlo.max() + 1.0


def _draw_land(ax, lat0, lon0, view, n):
    """GSHHG land filled (levels judged on an n x n grid over the view, the
    rule of sabat's land/sea test) and the shorelines drawn over it. Returns
    (shoreline segments, land cells of the grid)."""
    cx, cy, hx, hy = _box(view)
    path = geo.gshhg_file(2 * max(hx, hy))
    if path is None:
        ax.text(0.01, 0.01, "coastlines: install gmt-gshhg", transform=ax.transAxes, fontsize=8)
        return 0, 0
    gx = np.linspace(cx - hx, cx + hx, n)
    gy = np.linspace(cy - hy, cy + hy, max(int(n * hy / hx), 10))
    X, Y = np.meshgrid(gx, gy)
    la, lo = geo.aeqd_inverse(lat0, lon0, X, Y)
    land = (geo.gshhg_levels(path, la, lo) % 2 == 1).astype(float)
    if land.any():
        cs = ax.contourf(X, Y, land, levels=[0.5, 1.5], colors=[LAND_COLOUR], zorder=0.5)
        for c in cs.collections:
            c.set_gid("land")
    lat_min, lat_max, lon_min, lon_max = _view_lonlat_box(lat0, lon0, view)
    count = 0
    for level, lat, lon in geo.gshhg_segments(path, lat_min, lat_max, lon_min, lon_max):
        x, y = geo.aeqd_forward(lat0, lon0, lat, lon)
        ax.plot(x, y, color="#444444" if level == 1 else OKABE_ITO["sky_blue"],
                lw=0.8 if level == 1 else 0.6, zorder=1, gid="coastline")
        count += 1
    return count, int(land.sum())


def _draw_graticule(ax, lat0, lon0, view, labels=True):
    """Parallels and meridians at round steps over the view, labelled where
    they leave the map's bottom (meridians) and left (parallels) edges.
    Returns {"lat": [...], "lon": [...]} of the lines drawn."""
    cx, cy, hx, hy = _box(view)
    x0, x1, y0, y1 = cx - hx, cx + hx, cy - hy, cy + hy
    lat_min, lat_max, lon_min, lon_max = _view_lonlat_box(lat0, lon0, view)
    lat_step = geo.nice_step_deg(lat_max - lat_min, 5)
    lon_step = geo.nice_step_deg(lon_max - lon_min, 6)
    drawn = {"lat": [], "lon": [], "labels": []}
    style = dict(color="#6b6b6b", lw=0.6, alpha=0.8, zorder=1.5, gid="graticule")
    lats = np.arange(np.ceil(lat_min / lat_step) * lat_step, lat_max + 1e-9, lat_step)
    lons = np.arange(np.ceil(lon_min / lon_step) * lon_step, lon_max + 1e-9, lon_step)
    lon_line = np.linspace(lon_min, lon_max, 400)
    lat_line = np.linspace(max(lat_min, -89.9), min(lat_max, 89.9), 400)
    box = dict(facecolor="white", alpha=0.8, lw=0, pad=1.0)
    for la in lats:
        if abs(la) >= 90.0:
            continue
        x, y = geo.aeqd_forward(lat0, lon0, np.full_like(lon_line, la), lon_line)
        ax.plot(x, y, **style)
        drawn["lat"].append(float(la))
        if labels:
            hit = _edge_crossing(y, x, x0, y0, y1)  # where x = x0 (left edge)
            if hit is not None:
                t = ax.text(x0, hit, " " + geo.format_lat(la), ha="left", va="center",
                            fontsize=8, color="#333333", zorder=8, bbox=box, gid="graticule_label")
                drawn["labels"].append(t)
    for lo in lons:
        x, y = geo.aeqd_forward(lat0, lon0, lat_line, np.full_like(lat_line, lo))
        ax.plot(x, y, **style)
        drawn["lon"].append(float(lo))
        if labels:
            hit = _edge_crossing(x, y, y0, x0, x1)  # where y = y0 (bottom edge)
            if hit is not None:
                t = ax.text(hit, y0, geo.format_lon(lo), ha="center", va="bottom", fontsize=8,
                            color="#333333", zorder=8, bbox=box, gid="graticule_label")
                drawn["labels"].append(t)
    return drawn


def _edge_crossing(along, across, edge, lo, hi):
    """Where a polyline (along, across) crosses across == edge with along in
    [lo, hi]: the value of `along` there (the first such), else None."""
    d = across - edge
    idx = np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)
    for i in idx:
        f = d[i] / (d[i] - d[i + 1])
        v = along[i] + f * (along[i + 1] - along[i])
        if lo + 0.04 * (hi - lo) <= v <= hi - 0.04 * (hi - lo):
            return float(v)
    return None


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


SOBOL_OUTPUTS = {
    "float_altitude_m": "float altitude",
    "float_reached_s": "time to float",
    "float_duration_s": "float duration",
    "max_ascent_speed_mps": "max ascent speed",
    "final_altitude_m": "final altitude",
    "final_distance_km": "final distance from launch",
    "landing_distance_km": "landing distance",
}


def has_sobol(path):
    """Whether the ensemble file holds Sobol' indices (/sensitivity/sobol)."""
    with open_ensemble(path, "sensitivity") as f:
        return f.has("sensitivity/sobol")


def plot_sobol(path):
    """First-order (S1) and total (ST) Sobol' indices of each factor, one
    panel per output, as bars with their one-sigma bootstrap errors
    (/sensitivity/sobol, written by ``sabat ensemble --sensitivity N``).
    Returns a Plot."""
    with open_ensemble(path, "sensitivity") as f:
        if not f.has("sensitivity/sobol"):
            raise SabatFileError(
                f"{path}: no Sobol' indices (/sensitivity/sobol): run 'sabat ensemble FILE "
                "--sensitivity N' for them, or plot the rank correlations with --spearman")
        g = "sensitivity/sobol/"
        factors = list(f.dataset(g + "factors"))
        outputs = list(f.dataset(g + "outputs"))
        k, no = len(factors), len(outputs)
        s1 = np.asarray(f.dataset(g + "S1")).reshape(k, no)
        s1e = np.asarray(f.dataset(g + "S1_mcse")).reshape(k, no)
        st = np.asarray(f.dataset(g + "ST")).reshape(k, no)
        ste = np.asarray(f.dataset(g + "ST_mcse")).reshape(k, no)
        n = np.asarray(f.dataset(g + "n"))
        s1sum = np.asarray(f.dataset(g + "S1_sum"))
        base = f.attr("base_points", g.rstrip("/"))
        flights = f.attr("flights", g.rstrip("/"))
        method = f.attr("sampling_method", g.rstrip("/"))
        title = _title(f)
    if no == 0:
        raise SabatFileError(f"{path}: /sensitivity/sobol has no output with at least 2 usable rows")
    ncols = 2 if no > 1 else 1
    nrows = (no + ncols - 1) // ncols
    fig, axes = new_figure(5.2 * ncols + 1.2, 0.75 + (0.32 * k + 0.9) * nrows, nrows, ncols,
                           sharex=True, squeeze=False)
    y = np.arange(k)
    h = 0.38
    c1, ct = OKABE_ITO["blue"], OKABE_ITO["vermillion"]
    for o in range(nrows * ncols):
        ax = axes[o // ncols][o % ncols]
        if o >= no:
            ax.set_visible(False)
            continue
        ax.barh(y - h / 2, s1[:, o], height=h, xerr=s1e[:, o], color=c1, ecolor="#333333",
                capsize=2, label="first order S1")
        ax.barh(y + h / 2, st[:, o], height=h, xerr=ste[:, o], color=ct, ecolor="#333333",
                capsize=2, label="total ST")
        ax.axvline(0.0, color="black", linewidth=0.8)
        ax.set_yticks(y, factors if o % ncols == 0 else [""] * k)
        ax.invert_yaxis()
        ax.set_xlim(-0.1, 1.15)
        ax.grid(axis="y", visible=False)
        ax.set_title(f"{SOBOL_OUTPUTS.get(outputs[o], outputs[o])}  (ΣS1 = {s1sum[o]:.2f}, "
                     f"{int(n[o])} rows)", fontsize=11)
        if o // ncols == nrows - 1 or o + ncols >= no:
            ax.set_xlabel("share of the output's variance [1]")
    axes[0][0].legend(loc="lower right")
    fig.suptitle(f"{title}\nSobol' indices: {base} base points, {flights} flights ({method} base "
                 "points), ±1σ bootstrap")
    data = {"factors": factors, "outputs": outputs, "S1": s1, "S1_mcse": s1e, "ST": st,
            "ST_mcse": ste, "n": n}
    return Plot(fig, data)
