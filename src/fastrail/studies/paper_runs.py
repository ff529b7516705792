"""The runs behind ``fastrail paper``: Tables I and II, the rows beyond the paper and the DP reference.

The runs fall into two halves, one per kernel family: the diesel's (Table I, its time allocation, the
DP reference) and the hybrid's (Table II's hybrid rows, its allocation and ECMS). On an empty JIT cache
the halves compile at once in two processes (``studies.first_run``).
"""

from dataclasses import dataclass

from ..solve.inputs import PAPER_SETTINGS as PAPER, SearchSettings

REFINED_SUBSECTIONS = (1, 8)  # short ones: the refined grid costs ~16x the default
RESERVE = 0.10  # the paper's running-time reserve


@dataclass(frozen=True)
class PaperRuns:
    """Every journey, allocation and reference that ``fastrail paper`` prints."""

    fastest: object  # the diesel's time-optimal Journey
    optimised: object  # the diesel's fuel-optimised Journey (paper method, +10 %; every run here is the
    # paper's method, SearchSettings(method="paper"), but the eco row of ``beyond``)
    hybrid_fastest: object
    hybrid_1: object
    hybrid_2: object
    beyond: list  # (label, journey, the paper-method journey it is compared with, note)
    gaps: object = None  # studies.optimal_reference.GapReport, or None without the reference
    refined: object = None  # the same on the refined grid for REFINED_SUBSECTIONS


def _inputs():
    from ..io.toml import load_track, load_vehicle

    return load_vehicle("vt642"), load_vehicle("vt642-hybrid"), load_track("maintalbahn")


def beyond_eco(jobs):
    """The eco regime family (``SearchSettings.method="eco"``, the default of ``optimise``) on the paper
    journey's running times (the paper method's minimum times + RESERVE, as ``optimise`` takes them): the
    same timetable, driven by the family that coasts into limit drops and ahead of steep descents (per
    subsection the cheapest of it and the paper's family). In the diesel's half: as a third task of the
    first run's two workers it took longer (measured 223 against 201 s)."""
    from ..solve.api import optimise
    from ..solve.journey import running_time_targets

    vehicle, _, track = _inputs()
    times = running_time_targets(vehicle, track, RESERVE, settings=PAPER)
    return {"eco": optimise(vehicle, track, running_times_s=times, n_jobs=jobs, settings=SearchSettings(method="eco"))}


def diesel_half(jobs, reference):
    """The diesel's runs: Table I, its optimal time allocation and (``reference``) the DP reference."""
    from ..solve.allocation import allocate_time
    from ..solve.api import optimise, time_optimal

    vehicle, _, track = _inputs()
    out = {"fastest": time_optimal(vehicle, track, method="paper"),
           "optimised": optimise(vehicle, track, reserve=RESERVE, n_jobs=jobs, settings=PAPER)}
    out["allocation"] = allocate_time(vehicle, track, reserve=RESERVE, n_jobs=jobs, settings=PAPER)
    out.update(beyond_eco(jobs))
    if reference:
        from .optimal_reference import optimality_gaps

        opt = out["optimised"]
        out["gaps"] = optimality_gaps(vehicle, track, opt, n_jobs=jobs, refine=False)
        out["refined"] = optimality_gaps(vehicle, track, opt, n_jobs=jobs, refine=True, indices=REFINED_SUBSECTIONS)
    return out


def hybrid_half(jobs, compile_ahead=False):
    """The hybrid's runs: Table II's hybrid rows, its optimal time allocation and the ECMS rows.

    The hybrid's running times come from the diesel's step loop (``kernels.families.timing_record``),
    so most hybrid runs need diesel kernels too. ``compile_ahead``: first compile what needs none of the
    diesel's paper kernels, which a diesel half running at the same time compiles meanwhile: the diesel's
    braking-curve step loop (its half's last runs, the eco row, then load it from the cache instead of
    compiling it there) and the hybrid's own step loop; by then the diesel's step loop is in the cache
    for the hybrid's running times."""
    from ..solve.allocation import allocate_time
    from ..solve.api import evaluate_section, optimise, time_optimal

    diesel, hybrid, track = _inputs()
    if compile_ahead:
        evaluate_section(diesel, track, 0, 1.0, method="eco")
        evaluate_section(hybrid, track, 0, 1.0, method="paper")
    out = {"fastest": time_optimal(hybrid, track, method="paper"),
           "hybrid_1": optimise(hybrid, track, reserve=RESERVE, n_jobs=jobs, settings=PAPER),
           "hybrid_2": optimise(hybrid, track, reserve=RESERVE, n_jobs=jobs, optimise_braking=True, settings=PAPER),
           "allocation": allocate_time(hybrid, track, reserve=RESERVE, n_jobs=jobs, settings=PAPER)}
    for balance in ("subsection", "journey"):
        out[f"ecms_{balance}"] = optimise(hybrid, track, reserve=RESERVE, n_jobs=jobs, strategy="ecms",
                                          soc_balance=balance, settings=PAPER)
        out[f"ecms_alloc_{balance}"] = allocate_time(hybrid.replace(strategy="ecms"), track, reserve=RESERVE,
                                                     n_jobs=jobs, soc_balance=balance, settings=PAPER)
    return out


PLAN_NAMES = {"eco": "eco family", "eco-drops": "eco without coasting ahead of descents",
              "curve": "paper's family on the braking curves", "paper": "paper's family"}


def plans_note(journey):
    """Which planner ran how many subsections of an eco journey (``settings["plans"]``)."""
    plans = journey.settings["plans"]
    counts = {p: plans.count(p) for p in PLAN_NAMES if p in plans}
    return "subsections: " + ", ".join(f"{n} {PLAN_NAMES[p]}" for p, n in counts.items())


def _soc_note(journey):
    lo = min(min(s.soc_start, s.soc_end) for s in journey.sections)
    hi = max(max(s.soc_start, s.soc_end) for s in journey.sections)
    return f"SOC at the stops {lo:.2f}-{hi:.2f}"


def _assemble(d, h):
    vehicle, _, _ = _inputs()
    opt, hyb1 = d["optimised"], h["hybrid_1"]
    price_ml_s = 1000 * d["allocation"].price_kg_s / vehicle.fuel_density_kg_l
    beyond = [("diesel, eco regime family", d["eco"], opt, plans_note(d["eco"])),
              ("diesel, optimal time allocation", d["allocation"].optimal, opt, f"time price {price_ml_s:.1f} ml/s"),
              ("hybrid-1, optimal time allocation", h["allocation"].optimal, hyb1, "")]
    for balance in ("subsection", "journey"):
        j = h[f"ecms_{balance}"]
        beyond.append((f"hybrid-1, ECMS, SOC balanced per {balance}", j, hyb1, _soc_note(j)))
    for balance in ("subsection", "journey"):
        j = h[f"ecms_alloc_{balance}"].optimal
        beyond.append((f"hybrid-1, ECMS per {balance} + allocation", j, hyb1, _soc_note(j)))
    return PaperRuns(d["fastest"], opt, h["fastest"], hyb1, h["hybrid_2"], beyond, d.get("gaps"), d.get("refined"))


def paper_runs(jobs=2, reference=True, split=None):
    """Every run of ``fastrail paper`` (``jobs`` threads per half; ``reference``: the DP reference too).

    ``split``: the two halves in two worker processes at once (True), or one after the other here
    (False); None: two processes on a first run (:class:`fastrail.studies.first_run.FirstRun`).
    The results are the same either way."""
    from .first_run import FirstRun

    d, h = FirstRun(jobs, split).map(_half, [("diesel", jobs, reference), ("hybrid", jobs, reference)])
    return _assemble(d, h)


def _half(which, jobs, reference):
    # step loops the diesel's paper kernels are not needed for first: in two processes they compile while the
    # other compiles those (one after the other it costs two extra runs of a subsection)
    return diesel_half(jobs, reference) if which == "diesel" else hybrid_half(jobs, compile_ahead=True)
