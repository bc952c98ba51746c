"""Launch-window plot: the risk of every candidate launch time, go marked.

Few candidates (up to ``HEATMAP_MAX``) are drawn as a heat map, one row per
risk and one column per candidate in time order, with a "go" row above it
and the deciding risk of each candidate outlined. Many candidates (a year of
days) are drawn against a date axis: one line per risk, a "go" strip and a
strip coloured by the deciding risk. Both show the mean float altitude and
duration of each candidate below, with the mission's minima.
"""

import os
from datetime import datetime, timezone

import numpy as np

from .reader import SabatFile, SabatFileError
from .style import OKABE_ITO, Plot, new_figure

#: Up to this many candidates the risks are a heat map, beyond a time axis.
HEATMAP_MAX = 40
#: Up to this many candidates the heat-map cells carry their probability.
ANNOTATE_MAX = 24
#: Up to this many candidates the cells also carry the 95 % Wilson interval.
INTERVAL_MAX = 8

#: Colour, marker and line style per risk (green is kept for "go").
RISK_STYLE = {
    "float_too_low": (OKABE_ITO["blue"], "o", "-"),
    "float_too_short": (OKABE_ITO["sky_blue"], "s", "--"),
    "outside_recovery": (OKABE_ITO["purple"], "^", "-"),
    "at_sea": (OKABE_ITO["vermillion"], "v", "-"),
    "forbidden_zone": (OKABE_ITO["black"], "D", ":"),
    "too_far": (OKABE_ITO["orange"], "P", "-."),
}
GO_COLOUR = OKABE_ITO["green"]
NO_COLOUR = "#e6e6e6"


def _risk_style(name):
    return RISK_STYLE.get(name, (OKABE_ITO["yellow"], "x", "-"))


def open_window(path):
    """Opens a window file and checks its groups."""
    f = SabatFile(path, "sabat-window")
    try:
        for g in ("risks", "mission"):
            f.group(g)
    except SabatFileError:
        f.close()
        raise
    return f


def read_window(f):
    """The risk table of an opened window file, rows sorted by launch time.

    Returns a dict: ``launch_time_unix`` [s], ``launch_time`` (ISO strings),
    ``go`` (bool), ``deciding_risk``, ``members``, ``members_evaluated``,
    ``risk_names``, ``threshold``, ``applicable`` (bool), ``p``, ``p_lo``,
    ``p_hi`` ([risk][candidate], NaN where the risk is not applicable),
    ``float_altitude_m``, ``float_duration_s``, ``order`` (file rows drawn,
    left to right).
    """
    names = [str(n) for n in np.atleast_1d(f.dataset("mission/risk_names"))]
    threshold = np.atleast_1d(f.dataset("mission/threshold")).astype(np.float64)
    applicable = np.atleast_1d(f.dataset("mission/applicable")).astype(bool)
    if len(threshold) != len(names) or len(applicable) != len(names):
        raise SabatFileError(f"{f.path}: /mission/threshold and /mission/applicable do not match "
                             f"/mission/risk_names ({len(names)} risks)")
    t = np.atleast_1d(f.dataset("risks/launch_time_unix")).astype(np.float64)
    n = len(t)
    if n == 0:
        raise SabatFileError(f"{f.path}: the window has no candidates (/risks is empty)")

    def column(name, dtype=None):
        v = np.atleast_1d(f.dataset(f"risks/{name}"))
        if len(v) != n:
            raise SabatFileError(f"{f.path}: /risks/{name} has {len(v)} values, "
                                 f"/risks/launch_time_unix {n}")
        return v.astype(dtype) if dtype is not None else v

    order = np.argsort(t, kind="stable")
    out = {
        "launch_time_unix": t[order],
        "launch_time": [str(s) for s in column("launch_time")[order]],
        "go": column("go", bool)[order],
        "deciding_risk": [str(s) for s in column("deciding_risk")[order]],
        "members": column("members", np.int64)[order],
        "members_evaluated": column("members_evaluated", np.int64)[order],
        "float_altitude_m": column("float_altitude_mean_m", np.float64)[order],
        "float_duration_s": column("float_duration_mean_s", np.float64)[order],
        "risk_names": names,
        "threshold": threshold,
        "applicable": applicable,
        "order": order,
    }
    for key in ("p", "p_lo", "p_hi"):
        m = np.full((len(names), n), np.nan)
        for i, r in enumerate(names):
            if applicable[i]:
                m[i] = column(f"{key}_{r}" if key == "p" else f"p_{r}_{key[2:]}", np.float64)[order]
        out[key] = m
    return out


def _members(f, w):
    m = f.attr("members_per_candidate")
    if m is None:
        m = int(w["members"].max())
    return int(m)


def _short_times(iso):
    """Column labels: the date, plus the hour when the candidates differ in it."""
    hours = {s[11:16] for s in iso}
    if len(hours) <= 1:
        return [s[:10] for s in iso], (f" at {next(iter(hours))} UTC" if hours else "")
    return [f"{s[:10]}\n{s[11:16]}" for s in iso], ""


def _with_gaps(x, *ys):
    """x, ys with a NaN inserted where the step is over 1.5 times the usual one
    (days without a sounding are not bridged by a line)."""
    if len(x) < 3:
        return (x,) + ys
    step = np.diff(x)
    gap = np.flatnonzero(step > 1.5 * np.median(step))
    if gap.size == 0:
        return (x,) + ys
    xs = np.insert(np.asarray(x, dtype=np.float64), gap + 1, np.nan)
    return (xs,) + tuple(np.insert(np.asarray(y, dtype=np.float64), gap + 1, np.nan) for y in ys)


def plot_window(path):
    """Risk of every candidate launch time (see the module). Returns a Plot whose
    data holds the drawn table: ``probability``, ``p_lo``, ``p_hi``
    [risk][candidate] for ``risk_names``, ``go``, ``deciding_risk``,
    ``launch_time`` / ``launch_time_unix``, ``float_altitude_km``,
    ``float_duration_h`` and ``layout`` ("heatmap" or "timeline")."""
    with open_window(path) as f:
        w = read_window(f)
        name = f.attr("name") or ""
        members = _members(f, w)
        go_rule = f.attr("go_rule", "mission", "estimate")
        min_alt = f.attr("min_float_altitude_m", "mission")
        min_dur = f.attr("min_float_duration_s", "mission")
    n = len(w["launch_time_unix"])
    layout = "heatmap" if n <= HEATMAP_MAX else "timeline"
    n_go = int(np.sum(w["go"]))
    data = {
        "layout": layout,
        "risk_names": w["risk_names"],
        "threshold": w["threshold"],
        "applicable": w["applicable"],
        "probability": w["p"],
        "p_lo": w["p_lo"],
        "p_hi": w["p_hi"],
        "go": w["go"],
        "deciding_risk": w["deciding_risk"],
        "launch_time": w["launch_time"],
        "launch_time_unix": w["launch_time_unix"],
        "members": w["members"],
        "order": w["order"],
        "float_altitude_km": w["float_altitude_m"] / 1000.0,
        "float_duration_h": w["float_duration_s"] / 3600.0,
    }
    if layout == "heatmap":
        fig, axs = _draw_heatmap(w, data)
    else:
        fig, axs = _draw_timeline(w, data)
    _draw_float(axs[-1], data, layout, min_alt, min_dur)
    rule = "upper end of the 95 % interval" if go_rule == "upper" else "probability"
    head = f"{name}: launch-window risk" if name else "Launch-window risk"
    fig.suptitle(f"{head} ({os.path.basename(str(path))})\n"
                 f"{n} candidate{'s' if n != 1 else ''} × {members} members, {n_go} go "
                 f"(go: every {rule} below its threshold)")
    return Plot(fig, data)


def _risk_label(name, threshold, applicable):
    if not applicable:
        return f"{name} (not set)"
    return f"{name} (< {threshold:.2g})"


def _draw_heatmap(w, data):
    n = len(w["launch_time_unix"])
    names = w["risk_names"]
    nr = len(names)
    width = min(16.0, max(9.0, 4.0 + 0.8 * n))
    height = 2.2 + 0.55 * (nr + 1) + 2.4
    fig, axs = new_figure(width, height, 3, 1, sharex=True,
                          gridspec_kw={"height_ratios": [0.55, 0.55 * nr, 2.4]})
    ax_go, ax, ax_fl = axs
    import matplotlib
    from matplotlib.patches import Rectangle
    # Go row.
    ax_go.grid(False)
    go_img = np.where(w["go"], 1.0, 0.0)[None, :]
    ax_go.imshow(go_img, cmap=matplotlib.colors.ListedColormap([NO_COLOUR, GO_COLOUR]),
                 vmin=0, vmax=1, aspect="auto", extent=(-0.5, n - 0.5, 0.5, -0.5), gid="go_row")
    for j, g in enumerate(w["go"]):
        ax_go.text(j, 0, "GO" if g else "no", ha="center", va="center",
                   fontsize=10 if n <= ANNOTATE_MAX else 7, fontweight="bold" if g else "normal",
                   color="white" if g else "#555555")
    ax_go.set_yticks([0], ["go"])
    ax_go.tick_params(axis="x", bottom=False)
    # Risks.
    cmap = matplotlib.colormaps["cividis"].copy()
    cmap.set_bad("#f4f4f4")
    ax.grid(False)
    im = ax.imshow(np.ma.masked_invalid(w["p"]), cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto",
                   extent=(-0.5, n - 0.5, nr - 0.5, -0.5), interpolation="nearest", gid="risk_heatmap")
    ax.set_yticks(range(nr), [_risk_label(r, t, a) for r, t, a in
                              zip(names, w["threshold"], w["applicable"])])
    fs = 10 if n <= 12 else 8
    for i in range(nr):
        if not w["applicable"][i]:
            ax.text((n - 1) / 2, i, "not a requirement of this mission", ha="center", va="center",
                    fontsize=9, color="#777777", style="italic")
            continue
        if n > ANNOTATE_MAX:
            continue
        for j in range(n):
            p = w["p"][i, j]
            if not np.isfinite(p):
                continue
            text = f"{p:.2f}"
            if n <= INTERVAL_MAX:
                text += f"\n[{w['p_lo'][i, j]:.2f}, {w['p_hi'][i, j]:.2f}]"
            over = p >= w["threshold"][i]
            ax.text(j, i, text, ha="center", va="center", fontsize=fs,
                    linespacing=1.1, fontweight="bold" if over else "normal",
                    color="white" if p < 0.55 else "black")
    # The deciding risk of each candidate: a thick frame.
    row_of = {r: i for i, r in enumerate(names)}
    frames = []
    for j, d in enumerate(w["deciding_risk"]):
        if d in row_of:
            i = row_of[d]
            ax.add_patch(Rectangle((j - 0.46, i - 0.44), 0.92, 0.88, fill=False,
                                   ec=OKABE_ITO["vermillion"] if not w["go"][j] else GO_COLOUR,
                                   lw=2.6 if n <= ANNOTATE_MAX else 1.8, gid="deciding"))
            frames.append((j, i))
    data["deciding_cells"] = frames
    for j in range(1, n):  # column separators
        ax.axvline(j - 0.5, color="white", lw=0.8)
    for i in range(1, nr):
        ax.axhline(i - 0.5, color="white", lw=0.8)
    cb = fig.colorbar(im, ax=[ax_go, ax], shrink=0.95, pad=0.01, aspect=12)
    cb.set_label("probability [1]")
    cb.set_ticks([0, 0.25, 0.5, 0.75, 1.0])
    ax.set_title("Risk per candidate (" + ("bold: at or over the threshold; " if n <= ANNOTATE_MAX
                                           else "") +
                 "frame: deciding risk, red no-go, green go)", fontsize=10)
    labels, common_hour = _short_times(w["launch_time"])
    ax_fl.set_xticks(range(n), labels, rotation=0 if n <= 10 else 90)
    ax_fl.set_xlabel(f"candidate launch time (UTC){common_hour}")
    ax_fl.set_xlim(-0.5, n - 0.5)
    return fig, axs


def _time_cells(tn):
    """Left and right edge of each candidate's cell on a date axis: halfway to its
    neighbours, at most half the usual step wide (a missing day stays blank)."""
    step = float(np.median(np.diff(tn))) if len(tn) > 1 else 1.0
    mid = (tn[1:] + tn[:-1]) / 2
    lo = np.concatenate([[tn[0] - step / 2], np.maximum(mid, tn[1:] - step / 2)])
    hi = np.concatenate([np.minimum(mid, tn[:-1] + step / 2), [tn[-1] + step / 2]])
    return lo, hi


def _mesh_columns(lo, hi):
    """Edges of a pcolormesh over the cells and, per mesh column, the candidate it
    shows (-1: a gap between candidates)."""
    edges, cols = [lo[0]], []
    for j in range(len(lo)):
        if j > 0 and lo[j] > edges[-1] + 1e-9:
            cols.append(-1)
            edges.append(lo[j])
        cols.append(j)
        edges.append(hi[j])
    return np.asarray(edges), np.asarray(cols)


#: Up to this many go days are named above the go strip (in rows that keep
#: the labels apart); more would be a list, not a label.
MAX_GO_LABELS = 12


def _label_go_days(fig, ax_go, tn, w):
    """Names each go day above the go strip, centred on its day, in the
    lowest row where it does not overlap the labels already placed
    (measured in the drawn figure). Returns the annotations."""
    fig.canvas.draw()  # the layout, for the axes' width
    renderer = fig.canvas.get_renderer()
    width_px = ax_go.get_window_extent(renderer).width
    x0, x1 = ax_go.get_xlim()
    row_end = []  # per row: the right end of its last label [axes fraction]
    placed = []
    for j in np.flatnonzero(w["go"]):
        text = w["launch_time"][j][:10]
        probe = ax_go.text(0, 0, text, fontsize=8)
        half = 0.5 * 1.2 * probe.get_window_extent(renderer).width / width_px + 0.004
        probe.remove()
        u = (tn[j] - x0) / (x1 - x0)
        row = next((r for r, end in enumerate(row_end) if end < u - half), len(row_end))
        if row == len(row_end):
            row_end.append(0.0)
        row_end[row] = u + half
        rise = 2 + 11 * row
        # Centred on its day (no leader line: it would cross the rows below).
        placed.append(ax_go.annotate(
            text, (tn[j], 1.0), xytext=(0, rise), textcoords="offset points", ha="center",
            va="bottom", fontsize=8, color="black", annotation_clip=False, gid="go_label"))
    return placed


def _draw_timeline(w, data):
    import matplotlib
    import matplotlib.dates as mdates
    from matplotlib.patches import Patch
    names = w["risk_names"]
    nr = len(names)
    t = np.array([datetime.fromtimestamp(s, tz=timezone.utc).replace(tzinfo=None)
                  for s in w["launch_time_unix"]], dtype="datetime64[s]")
    tn = mdates.date2num(t)
    data["time_num"] = tn
    lo, hi = _time_cells(tn)
    edges, cols = _mesh_columns(lo, hi)
    data["mesh_columns"] = cols
    fig, axs = new_figure(15, 4.6 + 0.45 * nr + 2.6, 4, 1, sharex=True,
                          gridspec_kw={"height_ratios": [0.5, 0.5 * nr, 0.5, 2.6]})
    ax_go, ax, ax_dec, ax_fl = axs

    def strip(values):
        m = np.full((values.shape[0], len(cols)), np.nan)
        m[:, cols >= 0] = values[:, cols[cols >= 0]]
        return np.ma.masked_invalid(m)

    # Go strip.
    ax_go.grid(False)
    ax_go.pcolormesh(edges, [0, 1], strip(np.where(w["go"], 1.0, 0.0)[None, :]),
                     cmap=matplotlib.colors.ListedColormap([NO_COLOUR, GO_COLOUR]), vmin=0, vmax=1,
                     gid="go_row")
    ax_go.set_yticks([0.5], ["go"])
    ax_go.set_ylim(0, 1)
    ax_go.tick_params(axis="x", bottom=False)
    n_go = int(np.sum(w["go"]))
    if 0 < n_go <= MAX_GO_LABELS:  # name the few go days, a single day is hard to find otherwise
        data["go_labels"] = _label_go_days(fig, ax_go, tn, w)
    # Risks.
    cmap = matplotlib.colormaps["cividis"].copy()
    cmap.set_bad("white")
    ax.grid(False)
    mesh = ax.pcolormesh(edges, np.arange(nr + 1) - 0.5, strip(w["p"]), cmap=cmap, vmin=0.0,
                         vmax=1.0, gid="risk_heatmap")
    ax.set_ylim(nr - 0.5, -0.5)
    ax.set_yticks(range(nr), [_risk_label(r, t, a) for r, t, a in
                              zip(names, w["threshold"], w["applicable"])])
    for i in range(nr):
        if not w["applicable"][i]:
            ax.axhspan(i - 0.5, i + 0.5, color="#f4f4f4", lw=0)
            ax.text(0.5, i, "not a requirement of this mission", transform=ax.get_yaxis_transform(),
                    ha="center", va="center", fontsize=9, color="#777777", style="italic")
    for i in range(1, nr):
        ax.axhline(i - 0.5, color="white", lw=1.0)
    cb = fig.colorbar(mesh, ax=[ax_go, ax, ax_dec], shrink=0.95, pad=0.01, aspect=14)
    cb.set_label("probability [1]")
    cb.set_ticks([0, 0.25, 0.5, 0.75, 1.0])
    ax.set_title("Risk per candidate (white: no candidate)", fontsize=10)
    # Deciding-risk strip.
    index = {r: i for i, r in enumerate(names)}
    dec = np.array([index.get(d, np.nan) for d in w["deciding_risk"]], dtype=np.float64)
    colours = [_risk_style(r)[0] for r in names]
    ax_dec.grid(False)
    ax_dec.pcolormesh(edges, [0, 1], strip(dec[None, :]),
                      cmap=matplotlib.colors.ListedColormap(colours), vmin=-0.5, vmax=nr - 0.5,
                      gid="deciding_row")
    ax_dec.set_yticks([0.5], ["deciding"])
    ax_dec.set_ylim(0, 1)
    present = [r for r in names if r in w["deciding_risk"]]
    ax_dec.legend([Patch(color=_risk_style(r)[0]) for r in present],
                  [f"deciding: {r}" for r in present], loc="upper center",
                  bbox_to_anchor=(0.5, -0.15), ncols=min(6, len(present)), fontsize=8,
                  frameon=False, handlelength=1.2)
    locator = mdates.AutoDateLocator(minticks=6, maxticks=14)
    fmt = mdates.ConciseDateFormatter(locator, formats=["%Y", "%Y-%m", "%Y-%m-%d", "%H:%M",
                                                        "%H:%M", "%S.%f"],
                                      zero_formats=["", "%Y", "%Y-%m", "%Y-%m-%d", "%H:%M",
                                                    "%H:%M"],
                                      show_offset=False)
    ax_fl.xaxis.set_major_locator(locator)
    ax_fl.xaxis.set_major_formatter(fmt)
    ax_fl.set_xlabel("candidate launch time (UTC)")
    ax_fl.set_xlim(edges[0], edges[-1])
    return fig, axs


def _draw_float(ax, data, layout, min_alt, min_dur):
    """Mean float altitude (left axis) and duration (right axis) per candidate."""
    alt, dur = data["float_altitude_km"], data["float_duration_h"]
    if layout == "heatmap":
        x = np.arange(len(alt), dtype=np.float64)
        xa, ya = x, alt
        xd, yd = x, dur
        ms = 6
    else:
        xa, ya = _with_gaps(data["time_num"], alt)
        xd, yd = _with_gaps(data["time_num"], dur)
        ms = 2.5
    ca, cd = OKABE_ITO["blue"], OKABE_ITO["orange"]
    ax.plot(xa, ya, color=ca, marker="o", ms=ms, lw=1.0, label="mean float altitude [km]",
            gid="float_altitude")
    if min_alt:
        ax.axhline(min_alt / 1000.0, color=ca, ls="--", lw=1.0, label="required altitude")
    ax.set_ylabel("float altitude [km]", color=ca)
    finite = np.isfinite(alt)
    if finite.any():
        lo = min(float(np.min(alt[finite])), (min_alt or np.inf) / 1000.0)
        hi = max(float(np.max(alt[finite])), (min_alt or -np.inf) / 1000.0)
        pad = max(0.1, 0.12 * (hi - lo))
        ax.set_ylim(lo - pad, hi + pad)
    ax2 = ax.twinx()
    ax2.grid(False)
    ax2.plot(xd, yd, color=cd, marker="s", ms=ms, lw=1.0, label="mean float duration [h]",
             gid="float_duration")
    if min_dur:
        ax2.axhline(min_dur / 3600.0, color=cd, ls="--", lw=1.0, label="required duration")
    ax2.set_ylabel("float duration [h]", color=cd)
    finite = np.isfinite(dur)
    top = max(float(np.max(dur[finite])) if finite.any() else 0.0, (min_dur or 0) / 3600.0)
    ax2.set_ylim(0, 1.12 * top if top > 0 else 1.0)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncols=4,
              fontsize=8, frameon=False)
