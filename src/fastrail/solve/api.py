"""The Python API of runs and journeys: validate, pack, call the kernels, wrap the results.

* :func:`evaluate_section` -- one planner evaluation of one subsection;
* :func:`time_optimal` -- full traction, cruise at the limit, full braking, no coasting;
* :func:`optimise` -- each subsection's time-optimal running time x (1 + reserve), s_cr by
  bisection for the time and p_va by golden section for minimum fuel (paper eq. 7), the
  subsections in parallel with joblib.
"""

import dataclasses


from .. import validation as val
from ..errors import FastrailError, InfeasibleError, SimulationError
from ..kernels.codes import (
    SEARCH_EARLY,
    SEARCH_INFEASIBLE,
    SEARCH_OK,
    SEARCH_TIME_JUMP,
)
from ..kernels.pack import max_steps_for, pack_limits, pack_vehicle
from ..kernels.pack_braking import packed_section
from ..kernels.search import solve_cruise_end
from ..kernels.section import NO_COAST
from .inputs import DEFAULT_SETTINGS, check_reserve, allocation_name, as_settings, as_track, as_vehicle, check_climbable, check_n_jobs, check_p_va, check_x_q, on_line, section_label, validate_journey
from .allocation import allocate_time
from .energy_management import with_strategy
from .sections import battery_sections, section_result
from .journey import journey_of, make_journey, optimised_sections, plans_record, running_time_targets, uniform_targets


def evaluate_section(vehicle, track, index, p_va, target_time_s=None, x=0.0, q=1.0, settings=None, braking=None,
                     method=None):
    """One planner evaluation of subsection ``index`` (0-based, journey order).

    With ``target_time_s`` the cruise end s_cr is found by bisection so that the running time
    equals it; without, the run does not coast (cruise until the braking point).

    Parameters
    ----------
    vehicle : HydroMechanicVehicle, HybridVehicle, SimpleVehicle or str
        The vehicle, or a built-in name / TOML path for :func:`load_vehicle`.
    track : Track or str
        The line, or a built-in name / TOML path for :func:`load_track`.
    index : int
        0-based subsection in journey order (forth, then back).
    p_va : float
        Desired-speed fraction in (0, 1]: v_d = p_va v_max [-]; for ``method="eco"`` up to 2 (above 1
        v_d = v_max and only the time price grows -- the drops' coast-to-brake speed, the descents'
        coasting points -- as the eco family's searches return it).
    target_time_s : float, optional
        Running time to meet by the cruise end s_cr [s]; None: no coasting.
    x : float
        Boosting factor of eq. (9) in [-1, 1], hybrid only; in (1, 2] the M/G drives as at x = 1 and
        recuperates only the share 2 - x (the SOC balance on a long descent) [-].
    q : float
        Braking-force factor in (0, 1]: F_b = q F_b,max [-].
    settings : SearchSettings, optional
        Tolerances of the bisection (default ``SearchSettings()``).
    braking : str, optional
        Braking method, ``"paper"`` or ``"curve"`` (``SearchSettings.braking``); None: the settings'
        (``braking="paper"`` alone is the paper's family).
    method : str, optional
        Regime family, ``"eco"`` or ``"paper"`` (``SearchSettings.method``); None: the settings' (default
        ``"eco"``).

    Returns
    -------
    SectionResult
    """
    vehicle, track = as_vehicle(vehicle), as_track(track)
    settings = as_settings(settings).choose(braking, method)
    n = len(track.sections)
    index = val.integer("index", index, 0, n - 1)
    p_va = check_p_va(p_va, settings.method)
    x, q = check_x_q(vehicle, x, q)
    section = track.sections[index]
    vehicle = on_line(vehicle, track)
    check_climbable(vehicle, section)
    if target_time_s is None:
        return section_result(vehicle, section, p_va, NO_COAST, q, None, x=x, braking=settings.plan)
    target = val.number("target_time_s", target_time_s, 0.0, 1e7, lo_open=True)
    veh, psec = pack_vehicle(vehicle), packed_section(section, vehicle, settings.plan, q)
    r = solve_cruise_end(veh, psec, section.length_m, p_va, q, target, pack_limits(settings, max_steps_for(section)))
    st, s_cr, t, sims = r.status, r.s_cr_m, r.time_s, r.simulations
    if st == SEARCH_INFEASIBLE:
        raise InfeasibleError(
            f"{section_label(section)}: target_time_s = {target:g} s cannot be met at p_va = {p_va:g}; "
            f"the run without coasting takes {t:.2f} s (raise p_va or the target)"
        )
    if st == SEARCH_EARLY:
        raise InfeasibleError(
            f"{section_label(section)}: target_time_s = {target:g} s is longer than coasting right after "
            f"the acceleration at p_va = {p_va:g} ({t:.2f} s); lower p_va or the target"
        )
    if st == SEARCH_TIME_JUMP:
        raise InfeasibleError(
            f"{section_label(section)}: target_time_s = {target:g} s cannot be met at p_va = {p_va:g}: the running "
            f"time jumps across it as s_cr moves (closest {t:.2f} s); change p_va or the target"
        )
    if st != SEARCH_OK:
        raise SimulationError(f"{section_label(section)}: simulation failed while solving s_cr")
    return section_result(vehicle, section, p_va, s_cr, q, target, simulations=sims, x=x, braking=settings.plan)


def time_optimal(vehicle, track, q=1.0, braking=None, method=None):
    """Time-optimal journey: full traction, cruise at the limit, full braking, no coasting.

    A hybrid's time-optimal run is purely diesel-driven (M/G off), as in the paper.

    Parameters
    ----------
    vehicle : HydroMechanicVehicle, HybridVehicle, SimpleVehicle or str
        The vehicle, or a built-in name / TOML path for :func:`load_vehicle`.
    track : Track or str
        The line, or a built-in name / TOML path for :func:`load_track`.
    q : float
        Braking-force factor in (0, 1]: F_b = q F_b,max [-].
    braking : str, optional
        Braking method: ``"paper"`` (constant deceleration q * brake_decel) or ``"curve"`` (braking
        curves from the real brake, resistance and gradient; ``SearchSettings.braking``); None: the
        method's.
    method : str, optional
        Regime family (``SearchSettings.method``, default ``"eco"``): the fastest run of ``"eco"`` is
        the curve method's, of ``"paper"`` the paper's (with ``braking``); ``braking="paper"`` alone is
        the paper's.

    Returns
    -------
    JourneyResult
    """
    vehicle, track = as_vehicle(vehicle), as_track(track)
    q = val.number("q", q, 0.0, 1.0, lo_open=True)
    braking = DEFAULT_SETTINGS.choose(braking, method).timing  # eco: full power, the limits, the braking curves
    vehicle = validate_journey(vehicle, track)
    settings_d = {"q": q} if braking == "paper" else {"q": q, "braking": braking}
    if vehicle.runs_on_battery:
        rows = [(sec, 1.0, NO_COAST, q, None, 1) for sec in track.sections]
        sections, dwell_j = battery_sections(vehicle, rows, braking)
        return make_journey("time-optimal", vehicle, track, sections, settings_d, dwell_energy_j=dwell_j)
    # a hybrid's time-optimal run is purely diesel-driven (the paper's 97.6 l row): M/G off
    run_as = vehicle.fastest_vehicle()
    sections = [section_result(run_as, sec, 1.0, NO_COAST, q, None, braking=braking) for sec in track.sections]
    return make_journey("time-optimal", vehicle, track, sections, settings_d, standing_vehicle=run_as)


def optimise(vehicle, track, reserve=0.10, n_jobs=2, settings=None, q=1.0, optimise_braking=False,
             running_times_s=None, allocation="uniform", total_time_s=None, windows=None,
             strategy="constant", soc_balance="subsection", braking=None, method=None):
    """Fuel-optimised journey: every subsection gets its time-optimal running time x (1 + reserve).

    Per subsection the cruise end s_cr is found by bisection to meet the time and the desired-
    speed fraction p_va by golden-section search for minimum fuel (paper eq. 7). For a hybrid
    vehicle the running times are the diesel vehicle's, and in every evaluation the boosting factor
    x is found by bisection so that the SOC ends where it started (Hybrid 1, eq. 10); with
    ``optimise_braking`` an outer golden-section search on the braking-force factor q wraps it
    (Hybrid 2, eq. 11). ``running_times_s`` (one per subsection, journey order) replaces the
    reserve-based running times, e.g. for a timetable. Subsections run in parallel on ``n_jobs``
    joblib workers; results are identical for any ``n_jobs``.

    Parameters
    ----------
    vehicle : HydroMechanicVehicle, HybridVehicle, SimpleVehicle or str
        The vehicle, or a built-in name / TOML path for :func:`load_vehicle`.
    track : Track or str
        The line, or a built-in name / TOML path for :func:`load_track`.
    reserve : float
        Running-time reserve per subsection as a fraction of its time-optimal running time
        (0.10 = 10 %) [-]. The time-optimal run is the method's own: the eco default brakes along the
        real braking curves, which stop sooner than the paper's constant deceleration, so at one reserve
        its timetable is shorter than ``method="paper"``'s (Hybrid 1 on the built-in line: 0.2-0.6 s a
        subsection). To compare methods, give both the same ``running_times_s``.
    n_jobs : int
        Parallel threads (-1: one per subsection).
    settings : SearchSettings, optional
        Tolerances of the searches (default ``SearchSettings()``).
    q : float
        Braking-force factor in (0, 1] when it is not optimised [-].
    optimise_braking : bool
        Hybrid, electric or battery-electric vehicles: also search q per subsection (the paper's
        Hybrid 2; for electric traction, gentler braking that the electric brake can take more of).
    running_times_s : sequence of float, optional
        Running time of every subsection in journey order, instead of the reserve [s].
    allocation : str
        ``"uniform"``: every subsection gets the same reserve (the paper); ``"optimal"``: the total
        running time is distributed over the subsections for minimum fuel (one marginal fuel price
        per second, see :func:`fastrail.allocate_time`).
    total_time_s : float, optional
        Total running time of the journey without dwell [s]; default: the sum of the reserve-based
        (or ``running_times_s``) running times. With ``"uniform"`` it sets one common reserve.
    windows : sequence of (int, float or None, float or None), optional
        ``(subsection index, earliest_s, latest_s)``: arrival window at the end of that subsection,
        in seconds since the journey's departure, dwell included (``"optimal"`` only) [-, s, s].
    strategy : str
        Hybrid energy management: ``"constant"`` (the paper's split x, eq. 9) or ``"ecms"``
        (equivalent consumption minimisation, see :mod:`fastrail.solve.energy_management`).
    soc_balance : str
        Hybrid only: ``"subsection"`` (SOC_end = SOC_start on every subsection, the paper's) or
        ``"journey"`` (one strategy parameter for the whole journey, SOC carried from subsection
        to subsection and balanced at the journey's end; trajectories from the per-subsection
        optimisation).
    braking : str, optional
        Braking method, ``"paper"`` or ``"curve"`` (``SearchSettings.braking``); None: the settings'
        (``braking="paper"`` alone is the paper's family).
    method : str, optional
        Regime family, ``"eco"`` or ``"paper"`` (``SearchSettings.method``); None: the settings' (default
        ``"eco"``).

    Returns
    -------
    JourneyResult
    """
    vehicle, track = as_vehicle(vehicle), as_track(track)
    vehicle = with_strategy(vehicle, strategy, soc_balance)
    reserve = check_reserve(reserve)
    n_jobs = check_n_jobs(n_jobs)
    settings = as_settings(settings).choose(braking, method)
    q = val.number("q", q, 0.0, 1.0, lo_open=True)
    if not isinstance(optimise_braking, bool):
        raise FastrailError(f"optimise_braking must be True or False, got {optimise_braking!r}")
    if optimise_braking and not vehicle.can_optimise_braking:
        raise FastrailError("optimise_braking needs a hybrid vehicle with its M/G enabled or an electric vehicle with "
                            "regenerative braking (it trades braking force for recuperation)")
    allocation = allocation_name(allocation, windows)
    vehicle = validate_journey(vehicle, track)
    if allocation == "optimal":
        return allocate_time(vehicle, track, total_time_s=total_time_s, windows=windows, reserve=reserve,
                             n_jobs=n_jobs, settings=settings, q=q, optimise_braking=optimise_braking,
                             running_times_s=running_times_s, soc_balance=soc_balance).optimal
    targets = running_time_targets(vehicle, track, reserve, q, running_times_s, settings)
    if total_time_s is not None:
        targets = uniform_targets(vehicle, track, total_time_s, q, settings)
    sections, record, _, plans = optimised_sections(vehicle, track, targets, n_jobs, q, optimise_braking, settings,
                                             soc_balance)
    settings_d = {"reserve": reserve, "q": q, "optimise_braking": optimise_braking, "allocation": "uniform",
                  "running_times_s": None if running_times_s is None and total_time_s is None else targets,
                  **dataclasses.asdict(settings), **plans_record(settings, plans)}
    return journey_of(vehicle, track, sections, settings_d, optimise_braking, soc_balance, record)


