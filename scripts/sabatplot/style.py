"""Common look of sabat plots: Okabe-Ito colours, font sizes, saving."""

import os
from dataclasses import dataclass, field

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .reader import SabatFileError  # noqa: E402

#: Okabe & Ito (2008) colour-blind-safe palette.
OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "purple": "#CC79A7",
}
#: Order used for series (black last: it is kept for reference lines).
CYCLE = [OKABE_ITO[k] for k in ("blue", "vermillion", "green", "orange", "purple", "sky_blue",
                                 "yellow", "black")]

#: Default resolution of raster output [dots per inch].
DPI = 100


@dataclass
class Plot:
    """A finished figure and the arrays drawn on it (name -> numpy array / value)."""

    figure: object
    data: dict = field(default_factory=dict)


def apply_style():
    """Sets readable fonts and the colour cycle for all following figures."""
    plt.rcParams.update({
        "font.size": 11,
        "axes.titlesize": 12,
        "axes.labelsize": 11,
        "xtick.labelsize": 10,
        "ytick.labelsize": 10,
        "legend.fontsize": 9,
        "figure.titlesize": 13,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "axes.prop_cycle": matplotlib.cycler(color=CYCLE),
        "lines.linewidth": 1.5,
        "savefig.dpi": DPI,
        "figure.dpi": DPI,
    })


def new_figure(width_in, height_in, nrows=1, ncols=1, **kw):
    """A figure with constrained layout (its pixel size is exactly width x height x DPI)."""
    apply_style()
    fig, axes = plt.subplots(nrows, ncols, figsize=(width_in, height_in), layout="constrained", **kw)
    return fig, axes


def save(plot, path, dpi=DPI):
    """Writes the figure as PNG or PDF, chosen by the extension of ``path``."""
    ext = os.path.splitext(path)[1].lower()
    if ext not in (".png", ".pdf"):
        raise SabatFileError(f"{path}: output must end in .png or .pdf (got '{ext or 'no extension'}')")
    try:
        plot.figure.savefig(path, dpi=dpi, format=ext[1:])
    except OSError as e:
        raise SabatFileError(f"{path}: cannot write ({e.strerror or e})") from None
    finally:
        plt.close(plot.figure)
