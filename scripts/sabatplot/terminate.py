"""Cut-down plan plot: the risks of every candidate cut-down time.

Reads ``/track/terminate`` of a ``sabat track --terminate`` output (an
ensemble file of the conditioned particles) and draws, against the cut-down
time, the overall risk with its 95 % interval, each of its parts that the
plan judged (at sea, outside the recovery zones, inside a forbidden zone, not
landed), the threshold ``--max-risk`` and the last cut-down time whose risk
stays at or below it.
"""

import os
from datetime import datetime, timezone

import numpy as np

from .reader import SabatFile, SabatFileError
from .style import OKABE_ITO, Plot, new_figure

#: The parts of the risk: dataset (or "not_landed", 1 - p_landed), label, colour, marker, style.
PARTS = [
    ("p_sea", "landing at sea", OKABE_ITO["blue"], "v", "--"),
    ("p_outside_recovery", "outside the recovery zones", OKABE_ITO["purple"], "^", "--"),
    ("p_forbidden", "inside a forbidden zone", OKABE_ITO["vermillion"], "D", ":"),
    ("not_landed", "not landed 2 h after the cut", OKABE_ITO["sky_blue"], "s", "-."),
]
RISK_COLOUR = OKABE_ITO["black"]
SAFE_COLOUR = OKABE_ITO["green"]


def read_plan(path):
    """The plan of a track file as a dict of numpy arrays in time order:
    ``cutdown_time_unix``, ``cutdown_time`` (ISO), ``risk``, ``risk_lo``,
    ``risk_hi`` (NaN when the file has no interval), ``parts`` (name ->
    probability, only the judged ones), ``max_risk``, ``last_safe`` (index,
    -1: none), ``rank``, ``members``, ``ess``, ``now`` (ISO)."""
    with SabatFile(path, "sabat-ensemble") as f:
        if f.attr("file_type_detail") != "sabat-track" or not f.has("track"):
            raise SabatFileError(f"{f.path}: an ensemble file but not a track file "
                                 "(written by 'sabat track'); use 'sabat-plot bands' or 'landing'")
        if not f.has("track/terminate"):
            raise SabatFileError(f"{f.path}: the track file has no cut-down plan "
                                 "(no group '/track/terminate'; run 'sabat track ... --terminate')")
        g = "track/terminate"
        t = np.atleast_1d(f.dataset(f"{g}/cutdown_time_unix")).astype(np.float64)
        n = len(t)
        if n == 0:
            raise SabatFileError(f"{f.path}: the cut-down plan has no candidates")

        def column(name, required=True):
            if not f.has(f"{g}/{name}"):
                if required:
                    raise SabatFileError(f"{f.path}: sabat-track file has no dataset '/{g}/{name}'")
                return np.full(n, np.nan)
            v = np.atleast_1d(f.dataset(f"{g}/{name}"))
            if len(v) != n:
                raise SabatFileError(f"{f.path}: /{g}/{name} has {len(v)} values, "
                                     f"/{g}/cutdown_time_unix {n}")
            return v

        order = np.argsort(t, kind="stable")
        out = {
            "cutdown_time_unix": t[order],
            "cutdown_time": [str(s) for s in column("cutdown_time")[order]],
            "risk": column("risk").astype(np.float64)[order],
            "risk_lo": column("risk_lo", False).astype(np.float64)[order],
            "risk_hi": column("risk_hi", False).astype(np.float64)[order],
            "rank": column("rank").astype(np.int64)[order],
            "max_risk": float(f.dataset(f"{g}/max_risk")),
            "ess": float(f.dataset(f"{g}/effective_sample_size"))
            if f.has(f"{g}/effective_sample_size") else float("nan"),
            "members": len(f.dataset("members/weight")) if f.has("members/weight") else 0,
            "now": f.attr("now", "track", ""),
            "name": f.attr("name") or "",
        }
        parts = {}
        for key, *_ in PARTS:
            v = (1.0 - column("p_landed").astype(np.float64) if key == "not_landed"
                 else column(key).astype(np.float64))[order]
            if np.isfinite(v).any():
                parts[key] = v
        out["parts"] = parts
        # The last candidate in time whose risk is at or below the threshold (as the planner).
        ok = np.flatnonzero(out["risk"] <= out["max_risk"])
        out["last_safe"] = int(ok[-1]) if ok.size else -1
    return out


def plot_terminate(path):
    """Risks against the cut-down time (see the module). Returns a Plot whose
    data holds what is drawn: ``cutdown_time_unix``, ``risk``, ``risk_lo``,
    ``risk_hi``, ``parts``, ``max_risk``, ``last_safe``, ``last_safe_time``."""
    import matplotlib.dates as mdates
    p = read_plan(path)
    n = len(p["risk"])
    t = np.array([datetime.fromtimestamp(s, tz=timezone.utc).replace(tzinfo=None)
                  for s in p["cutdown_time_unix"]], dtype="datetime64[s]")
    x = mdates.date2num(t)
    fig, ax = new_figure(11, 5.6)
    ms = 6 if n <= 40 else 2.5
    if np.isfinite(p["risk_lo"]).any():
        ax.fill_between(x, p["risk_lo"], p["risk_hi"], color=RISK_COLOUR, alpha=0.15, lw=0,
                        label="risk, 95 % interval (Wilson, n = ESS)", gid="risk_interval")
    ax.plot(x, p["risk"], color=RISK_COLOUR, marker="o", ms=ms, lw=2.0,
            label="risk (any of the failures)", gid="risk")
    for key, label, colour, marker, ls in PARTS:
        if key in p["parts"]:
            ax.plot(x, p["parts"][key], color=colour, marker=marker, ms=ms - 1, lw=1.2, ls=ls,
                    label=label, gid=key)
    ax.axhline(p["max_risk"], color=OKABE_ITO["vermillion"], lw=1.6, ls=(0, (6, 2)),
               label=f"threshold --max-risk {p['max_risk']:.2g}", gid="threshold")
    data = dict(p)
    data["time_num"] = x
    if p["last_safe"] >= 0:
        k = p["last_safe"]
        data["last_safe_time"] = p["cutdown_time"][k]
        ax.axvline(x[k], color=SAFE_COLOUR, lw=1.5, ls="--", gid="last_safe")
        ax.plot([x[k]], [p["risk"][k]], marker="*", ms=16, color=SAFE_COLOUR, ls="none",
                mec="black", mew=0.6, zorder=5,
                label=f"last safe cut-down {p['cutdown_time'][k][11:16]} UTC", gid="last_safe_marker")
        ax.annotate(f"last safe\n{p['cutdown_time'][k][11:16]} UTC", (x[k], 1.0),
                    xycoords=("data", "axes fraction"), xytext=(4, -4),
                    textcoords="offset points", ha="left", va="top", fontsize=9,
                    color=SAFE_COLOUR)
    else:
        data["last_safe_time"] = ""
        ax.text(0.5, 0.97, f"no candidate keeps the risk at or below {p['max_risk']:.2g}",
                transform=ax.transAxes, ha="center", va="top", fontsize=10,
                color=OKABE_ITO["vermillion"])
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("probability [1]")
    pad = 0.5 * (x[1] - x[0]) if n > 1 else 1.0 / 24
    ax.set_xlim(x[0] - pad, x[-1] + pad)
    span_days = x[-1] - x[0]
    locator = mdates.AutoDateLocator(minticks=4, maxticks=12)
    ax.xaxis.set_major_locator(locator)
    ax.xaxis.set_major_formatter(mdates.DateFormatter("%H:%M" if span_days < 1 else "%m-%d %H:%M"))
    ax.set_xlabel(f"cut-down time (UTC, {p['cutdown_time'][0][:10]})")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, fontsize=9)
    head = f"{p['name']}: cut-down risk" if p["name"] else "Cut-down risk"
    ess = f", ESS {p['ess']:.0f}" if np.isfinite(p["ess"]) else ""
    fig.suptitle(f"{head} ({os.path.basename(str(path))})\n{n} candidate"
                 f"{'s' if n != 1 else ''} from {p['cutdown_time'][0][11:16]} UTC, "
                 f"{p['members']} particles{ess}; now {p['now'][11:16]} UTC")
    return Plot(fig, data)
