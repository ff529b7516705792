"""Command line: ``fastrail optimise``, ``fastrail paper``, ``fastrail compare``, ``fastrail sweep``.

Errors are printed as one readable line (exit status 2), never as a traceback.
"""

import argparse
import json
import sys
import time

from ..errors import FastrailError, SimulationError
from ..solve.inputs import RESERVE_MAX


def _fmt_table(rows):
    head = f"{'':<26}{'s_f [m]':>10}{'t_f [s]':>10}{'V [l]':>10}{'E [kWh]':>10}{'saving [%]':>12}"
    out = [head]
    for label, res, saving in rows:
        fuel = f"{res.fuel_l:>10.1f}" if res.fuel_l is not None else f"{'-':>10}"
        out.append(f"{label:<26}{res.distance_m:>10.0f}{res.time_s:>10.0f}{fuel}{res.energy_kwh:>10.1f}"
                   f"{saving:>12.1f}")
    return "\n".join(out)


def _write_json(path, doc):
    """``--json``: an OS error on the path (a directory, read-only, a missing folder, a full disk) is one line."""
    from ..errors import path_error

    try:
        with open(path, "w") as fh:
            json.dump(doc, fh, indent=2)
    except OSError as exc:
        raise path_error("write", path, exc) from None


def _optimised(args, vehicle, track):
    """The time-optimal and fuel-optimised journeys of ``fastrail optimise`` (and the uniform one
    with ``--allocation optimal``)."""
    from .. import optimise, time_optimal

    fastest = time_optimal(vehicle, track, braking=args.braking, method=args.method)
    uniform = None
    if args.allocation == "optimal":
        from ..solve.allocation import allocate_time

        from ..solve.inputs import SearchSettings

        alloc = allocate_time(vehicle, track, total_time_s=args.total_time, reserve=args.reserve, n_jobs=args.jobs,
                              optimise_braking=args.optimise_braking, settings=SearchSettings().choose(args.braking, args.method))
        opt, uniform = alloc.optimal, alloc.uniform
    else:
        opt = optimise(vehicle, track, reserve=args.reserve, n_jobs=args.jobs, optimise_braking=args.optimise_braking,
                       total_time_s=args.total_time, braking=args.braking, method=args.method)
    return fastest, opt, uniform


def _cmd_optimise(args):
    from ..solve.inputs import as_track, as_vehicle
    from ..studies.first_run import FirstRun

    vehicle = as_vehicle(args.vehicle)
    track = as_track(args.track)
    t0 = time.perf_counter()
    # a first run of a hybrid: its step loop compiles in a worker while the diesel's times run here
    with FirstRun(args.jobs) as first:
        first.compile_step_loops([vehicle], track, here=[vehicle.timing_vehicle()])
        fastest, opt, uniform = _optimised(args, vehicle, track)
    wall = time.perf_counter() - t0
    print(f"vehicle {vehicle.name}, track {track.name}, reserve {100 * args.reserve:g} %, "
          f"{len(track.sections)} subsections, {opt.settings['method']} regime family")
    rows = [("time-optimal", fastest, 0.0)]
    if uniform is not None:
        rows.append((f"{opt.kind} uniform", uniform, uniform.saving_vs(fastest)))
        rows.append((f"{opt.kind} optimal", opt, opt.saving_vs(fastest)))
    else:
        rows.append((opt.kind, opt, opt.saving_vs(fastest)))
    print(_fmt_table(rows))
    if uniform is not None:
        print(f"optimal time allocation: {opt.saving_vs(uniform):.2f} % less than the uniform reserve for the same "
              f"total running time {opt.running_time_s:.0f} s")
    if getattr(vehicle, "kind", "") == "hybrid":
        print(f"braking energy at the wheel {opt.braking_energy_wheel_kwh:.1f} kWh, recuperated "
              f"{opt.recuperated_kwh:.1f} kWh ({100 * opt.recuperated_fraction:.0f} %); the hybrid runs the "
              "diesel's running times; time-optimal row: purely diesel-driven")
    print(f"({wall:.2f} s)")
    if args.energy:
        print()
        print(opt.energy_flow(vehicle))
    if args.out:
        opt.to_hdf5(args.out)
        print(f"fuel-optimised journey written to {args.out}")
    if args.csv:
        opt.to_csv(args.csv, step_s=args.step_s, step_m=args.step_m)
        step = f"{args.step_m:g} m" if args.step_m is not None else f"{args.step_s or 1.0:g} s"
        print(f"fuel-optimised trajectory written to {args.csv} (every {step})")
    if args.json:
        _write_json(args.json, {"time-optimal": fastest.summary(), "fuel-optimised": opt.summary(),
                                "saving_pct": opt.saving_vs(fastest)})
        print(f"summary written to {args.json}")
    return 0


def _cmd_paper(args):
    from ..studies.paper import beyond_rows_json, beyond_rows_text, table_i, table_i_json, table_ii, table_ii_json
    from ..studies.paper_runs import paper_runs

    t0 = time.perf_counter()
    runs = paper_runs(args.jobs, reference=not args.no_reference)
    wall = time.perf_counter() - t0
    fastest, opt, hyb_fast, hyb1, hyb2 = runs.fastest, runs.optimised, runs.hybrid_fastest, runs.hybrid_1, runs.hybrid_2
    print("fastrail reproduces Leska et al. on built-in data: vehicles vt642 and vt642-hybrid, track maintalbahn")
    print(table_i(fastest, opt))
    print()
    print(table_ii(opt, hyb_fast, hyb1, hyb2))
    print()
    print(beyond_rows_text(runs.beyond))
    if runs.gaps is not None:
        from ..studies.optimal_reference import format_gaps

        print()
        print(format_gaps(runs.gaps))
        checks = ", ".join(f"subsection {r.index}: {100 * r.refinement_change:+.2f} %" for r in runs.refined.rows)
        print(f"refinement check (the reference on the 2x refined grid): {checks}")
    print(f"({wall:.2f} s)")
    if args.json:
        _write_json(args.json, {
            "table_i": table_i_json(fastest, opt), "table_ii": table_ii_json(opt, hyb_fast, hyb1, hyb2),
            "beyond": beyond_rows_json(runs.beyond),
            "optimality_gap": None if runs.gaps is None else _gaps_json(runs.gaps, runs.refined)})
        print(f"tables written to {args.json}")
    if args.figures:
        from .plot import write_paper_figures

        write_paper_figures(args.figures, fastest, opt, hyb_fast, hyb1, hyb2)
    return 0


def _gaps_json(gaps, refined):
    rows = [{"index": r.index, "time_s": r.time_s, "heuristic_kg": r.heuristic, "reference_kg": r.reference,
             "gap_pct": 100 * r.gap} for r in gaps.rows]
    return {"rows": rows, "total_gap_pct": 100 * gaps.gap_total,
            "grid": {"ds_m": gaps.grid.ds_m, "da_m_s2": gaps.grid.da_m_s2},
            "refinement_change_pct": {str(r.index): 100 * r.refinement_change for r in refined.rows}}


def _cmd_compare(args):
    from ..studies.compare import compare

    names = [n.strip() for n in args.vehicles.split(",") if n.strip()]
    t0 = time.perf_counter()
    cmp = compare(args.track, names, reserve=args.reserve, timing=args.timing, co2_diesel_kg_l=args.co2_diesel_kg_l,
                  co2_grid_kg_kwh=args.co2_grid_kg_kwh, n_jobs=args.jobs, braking=args.braking, method=args.method)
    print(cmp.table())
    print(f"({time.perf_counter() - t0:.2f} s)")
    if args.json:
        _write_json(args.json, {"track": cmp.track, "timing": cmp.timing, "reserve": cmp.reserve, "method": cmp.method,
                                "co2_diesel_kg_l": cmp.co2_diesel_kg_l, "co2_grid_kg_kwh": cmp.co2_grid_kg_kwh,
                                "rows": cmp.as_dicts()})
        print(f"comparison written to {args.json}")
    return 0


def _cmd_sweep(args):
    from ..studies.sweep import load_spec, sweep

    spec = load_spec(args.spec)
    store = args.store or spec["store"] or "sweep.h5"
    backend = "dask" if (args.dask_scheduler or args.dask_local) else args.backend
    from ..solve.inputs import SearchSettings

    settings = SearchSettings().choose(args.braking, args.method or spec["method"])
    res = sweep(spec["vehicle"], spec["track"], spec["grid"], store=store, n_jobs=args.jobs, backend=backend,
                resume=args.resume, reserve=spec["reserve"], optimise_braking=spec["optimise_braking"], settings=settings,
                progress=False if args.quiet else None, dask_scheduler=args.dask_scheduler,
                dask_local=args.dask_local)
    print(f"{res.ran} cases run, {res.skipped} already in {res.store}, {len(res.failed)} failed, "
          f"{res.total} in all ({res.wall_s:.1f} s, {res.ran / max(res.wall_s, 1e-9):.1f} cases/s)")
    for cid, err in sorted(res.failed.items())[:10]:
        print(f"  case {cid}: {err}")
    return 0 if not res.failed else 1


def _jobs(text):
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--jobs takes a whole number >= 1 or -1, got {text!r}") from None
    if n < 1 and n != -1:
        raise argparse.ArgumentTypeError(f"--jobs takes a whole number >= 1 or -1, got {n}")
    return n


def _number_in(lo, hi, lo_open=False):
    """An argparse type: a finite number in [lo, hi] ((lo, hi] with ``lo_open``), the range in the message."""
    where = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"

    def parse(text):
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"takes a number in {where}, got {text!r}") from None
        if not (lo < x if lo_open else lo <= x) or not x <= hi:
            raise argparse.ArgumentTypeError(f"{x:g} is outside the allowed range {where}")
        return x

    return parse


_factor = _number_in(0.0, 10.0)  # CO2 factors [kg/l, kg/kWh]
_step = _number_in(0.0, 1e9, lo_open=True)  # CSV sampling step [s or m]
_reserve = _number_in(0.0, RESERVE_MAX)  # the API's own range (solve.inputs.check_reserve)


def _method_arguments(parser):
    parser.add_argument("--method", choices=("eco", "paper"), default=None,
                        help="regime family: eco (default) -- coasts into every limit drop and ahead of steep "
                             "descents, brakes along the real braking curves -- or the paper's (one cruise speed, "
                             "coast, brake)")
    parser.add_argument("--braking", choices=("paper", "curve"), default=None,
                        help="braking of the paper's family: its constant deceleration (the default with --method "
                             "paper; --braking paper alone is the paper's method) or braking curves from the real "
                             "brake, resistance and gradient (eco always brakes along them)")


def build_parser():
    from .. import __version__

    p = argparse.ArgumentParser(prog="fastrail", description="Fuel-optimal driving of diesel and hybrid trains.")
    p.add_argument("--version", action="version", version=f"fastrail {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    o = sub.add_parser("optimise", help="time-optimal and fuel-optimised journey on a line",
                       description="Time-optimal and fuel-optimised journey; prints a table shaped like Table I.")
    o.add_argument("--vehicle", default="vt642", help="built-in name, TOML path, or railtoolkit (.yaml) / OSRD (.json) "
                   "rolling stock (default vt642)")
    o.add_argument("--track", default="maintalbahn", help="built-in name, TOML path, or railtoolkit path (.yaml) / "
                   "TTOBench track (.json) (default maintalbahn)")
    o.add_argument("--reserve", type=_reserve, default=0.10, help="running-time reserve per subsection (default 0.10)")
    o.add_argument("--jobs", type=_jobs, default=2, help="parallel workers (default 2)")
    o.add_argument("--out", help="write the fuel-optimised journey to this HDF5 file")
    o.add_argument("--json", help="write a JSON summary to this file")
    o.add_argument("--csv", metavar="PATH", help="write the fuel-optimised trajectory as CSV to this file")
    step = o.add_mutually_exclusive_group()
    step.add_argument("--step-s", type=_step, default=None, metavar="S",
                      help="CSV: one row every S seconds (default 1)")
    step.add_argument("--step-m", type=_step, default=None, metavar="M", help="CSV: one row every M metres instead")
    o.add_argument("--allocation", choices=("uniform", "optimal"), default="uniform",
                   help="uniform: the same reserve on every subsection (the paper); optimal: the total running "
                        "time distributed for minimum fuel")
    o.add_argument("--total-time", type=float, default=None, metavar="S",
                   help="total running time without dwell [s] (default: time-optimal + reserve)")
    o.add_argument("--energy", action="store_true",
                   help="also print the energy-flow account of the fuel-optimised journey (fastrail.energy)")
    o.add_argument("--optimise-braking", action="store_true",
                   help="hybrid only: also search the braking-force factor q (the paper's Hybrid 2)")
    _method_arguments(o)
    o.set_defaults(func=_cmd_optimise)
    from ..studies.compare import CO2_DIESEL_KG_L, CO2_GRID_KG_KWH

    c = sub.add_parser("compare", help="fuel/energy, time and CO2 of several vehicles on one line",
                       description="Fuel-optimised journey of every vehicle (hybrid: Hybrid 1) on one line; prints "
                                   "fuel, energy, grid energy, time and CO2 per vehicle.")
    c.add_argument("--track", default="maintalbahn", help="built-in name or TOML path (default maintalbahn)")
    c.add_argument("--vehicles", default="vt642,vt642-hybrid,mireo-2,mireo-plus-b",
                   help="comma-separated built-in names or TOML paths (default vt642,vt642-hybrid,mireo-2,mireo-plus-b)")
    c.add_argument("--reserve", type=_reserve, default=0.10, help="running-time reserve per subsection (default 0.10)")
    c.add_argument("--timing", choices=("first", "own"), default="first",
                   help="first: every vehicle runs the first vehicle's running times (default); own: each its own")
    c.add_argument("--co2-diesel-kg-l", type=_factor, default=CO2_DIESEL_KG_L,
                   help=f"CO2 per litre of diesel (default {CO2_DIESEL_KG_L:g}, well-to-wheel, EN 16258)")
    c.add_argument("--co2-grid-kg-kwh", type=_factor, default=CO2_GRID_KG_KWH,
                   help=f"CO2 per kWh from the grid (default {CO2_GRID_KG_KWH:g}, German mix 2023, UBA)")
    c.add_argument("--jobs", type=_jobs, default=2, help="parallel workers (default 2)")
    c.add_argument("--json", help="write the comparison as JSON to this file")
    _method_arguments(c)
    c.set_defaults(func=_cmd_compare)
    w = sub.add_parser("sweep", help="a sensitivity sweep from a spec file into a resumable HDF5 store",
                       description="Run every case of a sweep spec (TOML: vehicle, track, [grid]) into an HDF5 "
                                   "store; finished cases survive an interruption and --resume skips them.")
    w.add_argument("spec", help="sweep spec TOML (see examples/sweep_reserve_mass.toml)")
    w.add_argument("--store", help="HDF5 store (default: the spec's store, else sweep.h5)")
    w.add_argument("--jobs", type=_jobs, default=2, help="parallel workers (default 2)")
    w.add_argument("--resume", action="store_true", help="continue an existing store of the same sweep")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    w.add_argument("--backend", choices=("threads", "loky"), default="threads",
                   help="local workers: threads of this process (default) or loky processes")
    dask = w.add_mutually_exclusive_group()
    dask.add_argument("--dask-scheduler", metavar="ADDRESS", help="run on an existing Dask cluster")
    dask.add_argument("--dask-local", metavar="N", type=_jobs, help="start a local Dask cluster of N workers")
    _method_arguments(w)
    w.set_defaults(func=_cmd_sweep)
    q = sub.add_parser("paper", help="the paper's tables reproduced on built-in data",
                       description="Reproduce the paper's Tables I and II on the built-in VT642 and Maintalbahn data.")
    q.add_argument("--jobs", type=_jobs, default=2, help="parallel workers (default 2)")
    q.add_argument("--json", help="write the tables as JSON to this file")
    q.add_argument("--no-reference", action="store_true",
                   help="skip the DP global-optimum reference and the optimality-gap table (~20 s)")
    q.add_argument("--figures", metavar="DIR", help="also write Figs. 5, 8, 9 and 10 as PNGs to DIR")
    q.set_defaults(func=_cmd_paper)
    from .plot import add_plot_command

    add_plot_command(sub)
    return p


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is not None and args.command in ("optimise", "compare", "sweep", "paper"):
        from ..kernels import cache_is_cold

        if cache_is_cold():
            print("fastrail: compiling kernels, first run only (a minute or two; later runs load them from the "
                  "cache)", file=sys.stderr, flush=True)
    try:
        return args.func(args)
    except (FastrailError, SimulationError, OSError) as exc:
        print(f"fastrail: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fastrail: interrupted", file=sys.stderr)
        return 130

