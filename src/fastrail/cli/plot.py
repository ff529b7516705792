"""Command line figures: ``fastrail plot results.h5`` and ``fastrail paper --figures DIR``.

Both draw from results already computed (a saved HDF5 file, or the runs ``fastrail paper`` has just
made): nothing is re-run. matplotlib missing is a one-line error naming the extra to install.
"""

import os


def _section(text):
    import argparse

    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--section takes a 0-based subsection number, got {text!r}") from None


def add_plot_command(sub):
    """Register ``fastrail plot`` on the CLI's subparsers ``sub``."""
    p = sub.add_parser("plot", help="figure of a saved journey (speed, gear, engine, fuel; SOC for a hybrid)",
                       description="Draw a journey saved with `fastrail optimise --out` (or JourneyResult.to_hdf5) "
                                   "without re-running it: speed over distance with the speed limits shaded and "
                                   "the regimes coloured, stations marked, and panels of gear, engine speed, fuel "
                                   "rate and, for a hybrid, SOC and M/G power.")
    p.add_argument("results", help="HDF5 file of a journey")
    p.add_argument("--section", type=_section, help="draw only this subsection (0-based, journey order)")
    p.add_argument("--reference", metavar="FILE", help="another saved journey of the same line, overlaid dashed")
    p.add_argument("--out", help="PNG to write (default: the results file's name with .png, or -sK.png)")
    p.set_defaults(func=cmd_plot)


def cmd_plot(args):
    from ..plot import plot_journey
    from ..results import read_hdf5

    journey = read_hdf5(args.results)
    reference = read_hdf5(args.reference) if args.reference else None
    out = args.out
    if out is None:
        stem = os.path.splitext(args.results)[0]
        out = f"{stem}.png" if args.section is None else f"{stem}-s{args.section}.png"
    plot_journey(journey, reference=reference, section=args.section, out=out)
    print(f"figure written to {out}")
    return 0


def write_paper_figures(folder, fastest, opt, hyb_fast, hyb1, hyb2):
    """``fastrail paper --figures DIR``: Figs. 5, 8, 9 and 10 from the runs just made."""
    from ..plot import paper_figures

    for path in paper_figures(folder, fastest, opt, hyb_fast, hyb1, hyb2).values():
        print(f"figure written to {path}")
