"""Every hybrid energy-management strategy x SOC balance on one line, side by side."""

import math

from ..solve.api import optimise
from ..solve.energy_management import SOC_BALANCES, STRATEGIES


COMBINATIONS = tuple((s, b) for s in STRATEGIES for b in SOC_BALANCES)

def compare_strategies(vehicle, track, n_jobs=2, optimise_braking=False, **kwargs):
    """Every strategy x SOC balance on one hybrid and line: {(strategy, balance): JourneyResult}.

    Parameters
    ----------
    vehicle : HybridVehicle or str
        The hybrid, or a built-in name / TOML path.
    track : Track or str
        The line, or a built-in name / TOML path.
    n_jobs : int
        Parallel threads of each optimisation.
    optimise_braking : bool
        Also search the braking-force factor q (the paper's Hybrid 2).
    **kwargs
        Further keyword arguments of :func:`fastrail.optimise` (reserve, settings, ...).
    """
    return {(s, b): optimise(vehicle, track, n_jobs=n_jobs, optimise_braking=optimise_braking, strategy=s,
                             soc_balance=b, **kwargs)
            for s, b in COMBINATIONS}

def soc_range(journey):
    """(lowest, highest) SOC over a hybrid journey, every step start and the end [-].

    Parameters
    ----------
    journey : JourneyResult
        A hybrid journey.
    """
    lo, hi = math.inf, -math.inf
    for s in journey.sections:
        lo = min(lo, float(s.trajectory.soc.min()), s.soc_end)
        hi = max(hi, float(s.trajectory.soc.max()), s.soc_end)
    return lo, hi

def format_comparison(results):
    """A text table of :func:`compare_strategies`: fuel, saving vs constant/subsection, SOC range,
    recuperated energy.

    Parameters
    ----------
    results : dict
        {(strategy, balance): JourneyResult} as :func:`compare_strategies` returns.
    """
    base = results[("constant", "subsection")].fuel_l
    lines = [f"{'strategy':<10} {'SOC balance':<12} {'fuel [l]':>9} {'saving':>8} {'SOC range':>13} "
             f"{'recup. [kWh]':>13}"]
    for (s, b), j in results.items():
        lo, hi = soc_range(j)
        rec = sum(x.recuperated_j for x in j.sections) / 3.6e6
        lines.append(f"{s:<10} {b:<12} {j.fuel_l:9.2f} {100.0 * (base - j.fuel_l) / base:7.2f}% "
                     f"{lo:6.3f}-{hi:5.3f} {rec:13.2f}")
    return "\n".join(lines)
