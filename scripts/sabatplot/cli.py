"""Command line of sabat-plot: one sub-command per picture."""

import argparse
import sys

from .reader import SabatFileError
from . import style


def _cmd_flight(args):
    from .flight import plot_flight
    return plot_flight(args.file)


def _cmd_compare(args):
    from .flight import plot_compare
    labels = args.labels.split(",") if args.labels else None
    return plot_compare(args.files, labels)


def _cmd_bands(args):
    from .ensemble import plot_bands
    return plot_bands(args.file, members=args.members)


def _cmd_landing(args):
    from .ensemble import plot_landing
    return plot_landing(args.file, coastlines=not args.no_coastlines, tracks=args.tracks)


def _cmd_sensitivity(args):
    from .ensemble import has_sobol, plot_sensitivity, plot_sobol
    if not args.spearman and has_sobol(args.file):
        return plot_sobol(args.file)
    return plot_sensitivity(args.file)


def _cmd_window(args):
    from .window import plot_window
    return plot_window(args.file)


def _cmd_terminate(args):
    from .terminate import plot_terminate
    return plot_terminate(args.file)


def build_parser(window_available):
    """The argument parser (``window`` only when its reader is available)."""
    p = argparse.ArgumentParser(
        prog="sabat-plot",
        description="Pictures from sabat output files (PNG or PDF, chosen by the -o extension).")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name, help_text, func, default_out):
        s = sub.add_parser(name, help=help_text, description=help_text)
        s.add_argument("-o", "--output", default=default_out,
                       help=f"output image, .png or .pdf (default {default_out})")
        s.add_argument("--dpi", type=int, default=style.DPI, help="resolution of PNG output")
        s.set_defaults(func=func)
        return s

    s = add("flight", "one flight: altitude, vertical speed, C_d, temperatures, gas, ballast; events marked",
            _cmd_flight, "flight.png")
    s.add_argument("file", metavar="FLIGHT.h5")
    s = add("compare", "several flights overlaid (e.g. the three drag models)", _cmd_compare, "compare.png")
    s.add_argument("files", metavar="FLIGHT.h5", nargs="+")
    s.add_argument("--labels", help="comma-separated legend labels, one per file")
    s = add("bands", "ensemble altitude and vertical speed: mean, 1-sigma and 5-95 %% bands",
            _cmd_bands, "bands.png")
    s.add_argument("file", metavar="ENSEMBLE.h5")
    s.add_argument("--members", type=int, default=20,
                   help="draw up to this many stored member tracks thinly (0: none; default 20)")
    s = add("landing", "landing points, 1/2/3-sigma ellipses, probability grid, coastlines",
            _cmd_landing, "landing.png")
    s.add_argument("file", metavar="ENSEMBLE.h5")
    s.add_argument("--no-coastlines", action="store_true", help="do not draw GSHHG coastlines")
    s.add_argument("--tracks", type=int, default=20,
                   help="draw up to this many stored member tracks (0: none; default 20)")
    s = add("sensitivity", "Sobol' indices S1 and ST per output with their errors (a file of "
            "'sabat ensemble --sensitivity N'), else the rank correlations of the sampled parameters",
            _cmd_sensitivity, "sensitivity.png")
    s.add_argument("file", metavar="ENSEMBLE.h5")
    s.add_argument("--spearman", action="store_true",
                   help="the Spearman rank-correlation heat map even when Sobol' indices are present")
    if window_available:
        s = add("window", "launch-window risk per date and hour, go/no-go marked", _cmd_window, "window.png")
        s.add_argument("file", metavar="WINDOW.h5")
    s = add("terminate", "cut-down plan of 'sabat track --terminate': risks against cut-down time",
            _cmd_terminate, "terminate.png")
    s.add_argument("file", metavar="TRACK.h5")
    return p


def main(argv=None):
    """Runs sabat-plot; returns the exit code (0 ok, 2 bad input or usage, 1 failure)."""
    try:
        from . import window  # noqa: F401
        window_available = True
    except ImportError:
        window_available = False
    parser = build_parser(window_available)
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code in (0, None) else 2
    try:
        plot = args.func(args)
        style.save(plot, args.output, dpi=args.dpi)
    except SabatFileError as e:
        print(f"sabat-plot: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # unreadable or damaged HDF5 content
        print(f"sabat-plot: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 1
    print(f"sabat-plot: wrote {args.output}")
    return 0
