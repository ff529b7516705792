"""The runs behind ``fastrail paper``: Tables I and II, the rows beyond the paper and the DP reference.

The runs fall into two halves, one per kernel family: the diesel's (Table I, its time allocation, the
DP reference) and the hybrid's (Table II's hybrid rows, its allocation and ECMS). On an empty JIT cache
most of a first run is compiling the two families' step loops and searches, and Numba compiles in one
thread of a process at a time, so :func:`paper_runs` then runs the halves in two processes, one
family's compile on each core. On a warm cache the halves run one after the other in this process:
starting two workers that import fastrail and load the kernels costs more than it saves.
"""

from dataclasses import dataclass

REFINED_SUBSECTIONS = (1, 8)  # short ones: the refined grid costs ~16x the default
RESERVE = 0.10  # the paper's running-time reserve


@dataclass(frozen=True)
class PaperRuns:
    """Every journey, allocation and reference that ``fastrail paper`` prints."""

    fastest: object  # the diesel's time-optimal Journey
    optimised: object  # the diesel's fuel-optimised Journey (paper method, +10 %)
    hybrid_fastest: object
    hybrid_1: object
    hybrid_2: object
    beyond: list  # (label, journey, the paper-method journey it is compared with, note)
    gaps: object = None  # studies.optimal_reference.OptimalityGaps, or None without the reference
    refined: object = None  # the same on the refined grid for REFINED_SUBSECTIONS


def _inputs():
    from ..io.toml import load_track, load_vehicle

    return load_vehicle("vt642"), load_vehicle("vt642-hybrid"), load_track("maintalbahn")


def diesel_half(jobs, reference):
    """The diesel's runs: Table I, its optimal time allocation and (``reference``) the DP reference."""
    from ..solve.allocation import allocate_time
    from ..solve.api import optimise, time_optimal

    vehicle, _, track = _inputs()
    out = {"fastest": time_optimal(vehicle, track),
           "optimised": optimise(vehicle, track, reserve=RESERVE, n_jobs=jobs)}
    out["allocation"] = allocate_time(vehicle, track, reserve=RESERVE, n_jobs=jobs)
    if reference:
        from .optimal_reference import optimality_gaps

        opt = out["optimised"]
        out["gaps"] = optimality_gaps(vehicle, track, opt, n_jobs=jobs, refine=False)
        out["refined"] = optimality_gaps(vehicle, track, opt, n_jobs=jobs, refine=True, indices=REFINED_SUBSECTIONS)
    return out


def hybrid_half(jobs, own_step_loop_first=False):
    """The hybrid's runs: Table II's hybrid rows, its optimal time allocation and the ECMS rows.

    The hybrid's running times come from the diesel's step loop (``kernels.families.timing_record``),
    so most hybrid runs need diesel kernels too. ``own_step_loop_first``: compile the hybrid's step
    loop, which needs none, before anything else, so that a diesel half running at the same time has
    put the diesel's step loop into the cache by the time this half asks for it."""
    from ..solve.allocation import allocate_time
    from ..solve.api import evaluate_section, optimise, time_optimal

    _, hybrid, track = _inputs()
    if own_step_loop_first:
        evaluate_section(hybrid, track, 0, 1.0)
    out = {"fastest": time_optimal(hybrid, track),
           "hybrid_1": optimise(hybrid, track, reserve=RESERVE, n_jobs=jobs),
           "hybrid_2": optimise(hybrid, track, reserve=RESERVE, n_jobs=jobs, optimise_braking=True),
           "allocation": allocate_time(hybrid, track, reserve=RESERVE, n_jobs=jobs)}
    for balance in ("subsection", "journey"):
        out[f"ecms_{balance}"] = optimise(hybrid, track, reserve=RESERVE, n_jobs=jobs, strategy="ecms",
                                          soc_balance=balance)
        out[f"ecms_alloc_{balance}"] = allocate_time(hybrid.replace(strategy="ecms"), track, reserve=RESERVE,
                                                     n_jobs=jobs, soc_balance=balance)
    return out


def _soc_note(journey):
    lo = min(min(s.soc_start, s.soc_end) for s in journey.sections)
    hi = max(max(s.soc_start, s.soc_end) for s in journey.sections)
    return f"SOC at the stops {lo:.2f}-{hi:.2f}"


def _assemble(d, h):
    vehicle, _, _ = _inputs()
    opt, hyb1 = d["optimised"], h["hybrid_1"]
    price_ml_s = 1000 * d["allocation"].price_kg_s / vehicle.fuel_density_kg_l
    beyond = [("diesel, optimal time allocation", d["allocation"].optimal, opt, f"time price {price_ml_s:.1f} ml/s"),
              ("hybrid-1, optimal time allocation", h["allocation"].optimal, hyb1, "")]
    for balance in ("subsection", "journey"):
        j = h[f"ecms_{balance}"]
        beyond.append((f"hybrid-1, ECMS, SOC balanced per {balance}", j, hyb1, _soc_note(j)))
    for balance in ("subsection", "journey"):
        j = h[f"ecms_alloc_{balance}"].optimal
        beyond.append((f"hybrid-1, ECMS per {balance} + allocation", j, hyb1, _soc_note(j)))
    return PaperRuns(d["fastest"], opt, h["fastest"], hyb1, h["hybrid_2"], beyond, d.get("gaps"), d.get("refined"))


def split_by_default(jobs):
    """Whether :func:`paper_runs` runs its halves in two processes: with two or more workers, on a
    cache that holds no compiled kernel yet. (A cache that holds some kernels, say the diesel's
    after a ``fastrail optimise``, runs in this process and compiles the rest one after the other.)"""
    from ..kernels import cache_is_cold

    return jobs >= 2 and cache_is_cold()


def paper_runs(jobs=2, reference=True, split=None):
    """Every run of ``fastrail paper`` (``jobs`` threads per half; ``reference``: the DP reference too).

    ``split``: the two halves in two worker processes at once (True), or one after the other here
    (False); None chooses the workers when ``jobs`` >= 2 and no kernel is compiled on disk yet. The
    results are the same either way: every run is deterministic and the workers send them back pickled.
    """
    if split is None:
        split = split_by_default(jobs)
    if not split:
        return _assemble(diesel_half(jobs, reference), hybrid_half(jobs))
    from joblib import Parallel, delayed

    d, h = Parallel(n_jobs=2, backend="loky")([delayed(diesel_half)(jobs, reference), delayed(hybrid_half)(jobs, True)])
    return _assemble(d, h)
