"""From subsections to a journey: running-time targets, the optimised sections of a journey (search
rows checked, SOC balance, battery carried), dwell totals and the JourneyResult."""

import dataclasses
import json
import math

import numpy as np

from .. import validation as val
from ..errors import FastrailError, InfeasibleError, SimulationError
from ..kernels.codes import (
    OK,
    SEARCH_EARLY,
    SEARCH_INFEASIBLE,
    SEARCH_OK,
    SEARCH_SOC_HIGH,
    SEARCH_SOC_LOW,
    SEARCH_TIME_JUMP,
)
from ..kernels.pack import max_steps_for, pack_vehicle
from ..kernels.pack_braking import eco_is_curve, has_descent_feet, packed_section
from ..kernels.section import NO_COAST, run
from ..results import JourneyResult
from .inputs import as_settings, section_label
from .energy_management import balance_journey
from .sections import (
    battery_sections,
    carry_deficits,
    fastest_rows,
    idle_fuel_rate_kg_s,
    optimise_items,
    run_parallel,
    search_rows,
    section_result,
)


def dwell_totals(vehicle, track):
    """(dwell per subsection, fuel, energy, auxiliaries' energy) of the standing at the stops.

    Electric traction stands with its auxiliaries on (a battery-electric's come from the battery:
    see :func:`battery_sections`, which books them itself).
    """
    dwell = tuple(s.dwell_after_s for s in track.sections)
    rate = idle_fuel_rate_kg_s(vehicle)
    fuel = rate * sum(dwell)
    aux = getattr(vehicle, "aux_power_w", 0.0) * sum(dwell) if vehicle.is_electric else 0.0
    if vehicle.cost_is_energy:
        energy = aux
    else:
        energy = fuel * vehicle.engine.fuel_lhv_j_kg
    return dwell, fuel, energy, aux

def to_json(obj):
    def default(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        raise TypeError(type(o).__name__)

    if dataclasses.is_dataclass(obj):
        d = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
        d = {k: (dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v) for k, v in d.items()}
        d["kind"] = getattr(obj, "kind", type(obj).__name__)
        return json.dumps(d, default=default)
    return "{}"

def make_journey(kind, vehicle, track, sections, settings, standing_vehicle=None, dwell_energy_j=None):
    dwell, dwell_fuel, dwell_energy, dwell_aux = dwell_totals(standing_vehicle or vehicle, track)
    if dwell_energy_j is not None:
        dwell_energy = dwell_energy_j
    simple = vehicle.cost_is_energy
    return JourneyResult(
        kind=kind, vehicle_name=vehicle.name, track_name=track.name, sections=tuple(sections),
        dwell_s=dwell, dwell_fuel_kg=float(dwell_fuel), dwell_energy_j=float(dwell_energy),
        fuel_density_kg_l=None if simple else vehicle.fuel_density_kg_l, settings=settings,
        vehicle_json=to_json(vehicle), track_json=to_json(track), dwell_aux_j=float(dwell_aux),
    )

def section_plans(vehicle, section, settings):
    """The planners a subsection may run with ``settings`` (``SearchSettings.for_plan`` values), the
    settings' own first: for the eco family also the variants :func:`eco_fallback` searches there."""
    settings = as_settings(settings)
    plans = [settings.plan]
    if settings.method != "eco":
        return plans
    planner = vehicle.planning_vehicle()
    if settings.coast_descents and has_descent_feet(section, planner):
        # the coasting points ahead of a descent hold for a train that meets them holding or on full power
        # at the family's time price; where the approach meets them otherwise (a limit rise, a stop just
        # before) not coasting ahead may be the cheaper; only where the subsection has a steep descent
        # (elsewhere the two are one family)
        plans.append("eco-drops")
    if not eco_is_curve(section, planner):
        # where the eco family's run is the curve method's paper family's (no drop, nothing steep) the
        # eco row is that search's already
        plans.append("curve")
    if vehicle.can_optimise_braking:
        plans.append("paper")
    return plans


def slowest_time(vehicle, section, q=1.0, settings=None, cap_s=None):
    """Running time of the slowest run the searches reach [s]: desired speed ``p_floor`` x the limit,
    coasting from the end of the acceleration -- for the eco family the slowest of the variants it
    may run (:func:`section_plans`: rolling freely down a descent, its own is faster than the paper
    family's on the curves); None when it is slower than ``cap_s`` (the run stops there, so the check
    costs no more than the time it asks about).

    A subsection of a few metres never reaches even that desired speed: accelerating and braking, its
    running time is fixed at (almost) the time-optimal one, and no reserve can stretch it.
    """
    settings = as_settings(settings)
    steps = max_steps_for(section) if cap_s is None else min(max_steps_for(section), int(cap_s) + 2)
    plan = vehicle.planning_vehicle()
    veh = pack_vehicle(plan)
    slowest = 0.0
    for kind in section_plans(vehicle, section, settings):
        st, t = run(veh, packed_section(section, plan, kind, q), section.length_m, settings.p_floor, 0.0, q, 0.0,
                    0.5, steps)[:2]
        if st != OK or (cap_s is not None and t > cap_s):
            return None
        slowest = max(slowest, float(t))
    return slowest


def reachable_targets(vehicle, track, targets, q=1.0, settings=None):
    """Reserve-based running times, each at most its subsection's :func:`slowest_time` (a subsection
    too short to run slower keeps its fixed time: the reserve cannot be spent there)."""
    out = []
    for sec, target in zip(track.sections, targets):
        slow = slowest_time(vehicle, sec, q, settings, cap_s=target)
        out.append(target if slow is None else min(target, slow))
    return out


def time_range_text(vehicle, section, q, settings):
    """"feasible range [fastest, slowest] s" of a subsection, for an infeasible running time."""
    plan = vehicle.planning_vehicle()
    veh = pack_vehicle(plan)
    st, t_min = run(veh, packed_section(section, plan, as_settings(settings).timing, q), section.length_m, 1.0,
                    NO_COAST, q, 0.0, 0.5,
                    max_steps_for(section))[:2]
    t_max = slowest_time(vehicle, section, q, settings)
    lo = f"{t_min:.2f}" if st == OK else "?"
    hi = f"{t_max:.2f}" if t_max is not None else "?"
    return f"feasible range [{lo}, {hi}] s"


def infeasible_time_text(vehicle, section, target, status, q=1.0, settings=None):
    """Why a subsection's running time ``target`` cannot be met (a search ``status``), with the feasible
    range of running times (:func:`time_range_text`)."""
    rng = time_range_text(vehicle, section, q, settings)
    if status == SEARCH_INFEASIBLE:
        why = "it is below the minimum (time-optimal) running time of this vehicle"
        if vehicle.hybrid_active:
            why += " (a hybrid runs its diesel's running times; its own extra mass makes it slower)"
    elif status == SEARCH_EARLY:
        why = (f"it is above the slowest run the searches reach (desired speed p_floor = "
               f"{as_settings(settings).p_floor:g} of the top speed, coasting from the end of the acceleration)")
    else:
        why = "the running time jumps across it (no desired speed and cruise end meets it to time_tol_s)"
    return f"{section_label(section)}: running time {target:.2f} s cannot be met: {why}; {rng}"


def running_time_targets(vehicle, track, reserve=0.10, q=1.0, running_times_s=None, settings=None):
    """The running time of every subsection for :func:`optimise` [s]: the time-optimal time x
    (1 + ``reserve``) -- the diesel's for a hybrid, as in the paper -- at most the subsection's
    :func:`slowest_time`, or ``running_times_s`` (refused outside a subsection's feasible range)."""
    fastest = fastest_rows(vehicle.timing_vehicle(), track, q, as_settings(settings).timing)
    if running_times_s is None:
        return reachable_targets(vehicle, track, [t * (1.0 + reserve) for t, _ in fastest], q, settings)
    times = val.array("running_times_s", running_times_s, 0.0, 1e7, lo_open=True)
    if times.size != len(track.sections):
        raise FastrailError(f"running_times_s needs one time per subsection ({len(track.sections)}), "
                            f"got {times.size}")
    tol = as_settings(settings).time_tol_s
    for sec, (t_min, _), t in zip(track.sections, fastest, times):
        if t < t_min:
            what = f"is below the minimum running time {t_min:.2f} s"
        elif slowest_time(vehicle, sec, q, settings, cap_s=t - tol) is None:
            continue
        else:
            what = f"is above the maximum running time {slowest_time(vehicle, sec, q, settings):.2f} s"
        raise InfeasibleError(f"{section_label(sec)}: running_times_s[{sec.index}] = {t:.2f} s {what} "
                              f"({time_range_text(vehicle, sec, q, settings)})")
    return [float(t) for t in times]


def journey_of(vehicle, track, sections, settings_d, optimise_braking, soc_balance, record):
    """The JourneyResult of optimised sections, with the record of :func:`optimised_sections`."""
    settings_d = {**settings_d, **hybrid_settings(vehicle, soc_balance, record)}
    dwell_j = record.get("dwell_energy_j") if vehicle.runs_on_battery else None
    return make_journey(journey_kind(vehicle, optimise_braking, soc_balance), vehicle, track, sections, settings_d,
                    dwell_energy_j=dwell_j)

def journey_kind(vehicle, optimise_braking, soc_balance="subsection"):
    """``fuel-optimised``, ``hybrid-1``/``hybrid-2``, with ``-<strategy>-<balance>`` unless the paper's."""
    if not vehicle.hybrid_active:
        return "fuel-optimised"
    kind = "hybrid-2" if optimise_braking else "hybrid-1"
    if (vehicle.strategy, soc_balance) != ("constant", "subsection"):
        kind = f"{kind}-{vehicle.strategy}-{soc_balance}"
    return kind

def hybrid_settings(vehicle, soc_balance, journey):
    """The energy-management entries of a journey's settings (none for other vehicles)."""
    if not vehicle.hybrid_active:
        return {}
    out = {"strategy": vehicle.strategy, "soc_balance": soc_balance}
    if journey is not None and "soc_deficits" in journey:
        # carry_deficits' rule: (subsection, SOC at its start, SOC at its end) where it could not balance
        out.update(soc_deficits=[list(d) for d in journey["soc_deficits"]])
    elif journey is not None:
        out.update(journey_x=journey["x"], journey_simulations=journey["simulations"])
    return out

def uniform_targets(vehicle, track, total_time_s, q=1.0, settings=None):
    """Running times with one common reserve so that they add up to ``total_time_s`` [s]."""
    timing_vehicle = vehicle.timing_vehicle()
    fastest = [t for t, _ in fastest_rows(timing_vehicle, track, q, as_settings(settings).timing)]
    t_min = sum(fastest)
    total = val.number("total_time_s", total_time_s, t_min, 1e8)
    targets = [t * total / t_min for t in fastest]
    tol = as_settings(None).time_tol_s
    if any(slowest_time(vehicle, sec, q, settings, cap_s=t - tol) is not None
           for sec, t in zip(track.sections, targets)):
        # some subsection cannot run that slowly: the common reserve ends where the first one is spent
        slow = [slowest_time(vehicle, sec, q, settings) for sec in track.sections]
        t_max = t_min * min(math.inf if s_ is None else s_ / t for s_, t in zip(slow, fastest))
        raise InfeasibleError(f"total_time_s = {total:.2f} s cannot be met with one common reserve: the feasible "
                              f"range is [{t_min:.2f}, {t_max:.2f}] s")
    return targets

def eco_fallback(vehicle, track, targets, n_jobs, q, braking, settings, rows):
    """Per subsection, the cheapest of the eco family, the eco family without coasting ahead of descents
    (``"eco-drops"``, where the subsection has a steep descent), the paper's family on the same real
    braking curves (``"curve"``) and, for a vehicle that recuperates, the paper's family with its own
    constant deceleration (``"paper"``).

    The eco family coasts into every limit drop (and brakes after the coast only at its time price, up to
    p_va = 2), so its fastest run is slower than the minimum time: a time it cannot meet (or whose time
    jumps) runs the curve method's paper family; where that is cheaper it is taken too. The
    braking curves brake with the full force, but a vehicle that recuperates takes back more of a
    gentler braking (the hybrid's M/G is power-capped): on the built-in line Hybrid 1 on the curves
    alone costs 0.5 % more than the paper's method.
    Returns (rows, plans: a ``SearchSettings.for_plan`` value per subsection); costs one search per
    subsection, one more on one with a limit drop or a descent (where the eco family's run differs from the
    curve method's), one more on one with a steep descent and one more for a vehicle that recuperates.
    """
    kinds = [settings.plan] * len(rows)
    rows = list(rows)
    planner = vehicle.planning_vehicle()
    plans = [section_plans(vehicle, sec, settings) for sec in track.sections]
    for kind in ("eco-drops", "curve", "paper"):
        where = [i for i, p in enumerate(plans) if kind in p[1:]]
        if not where:
            continue
        items = [(track.sections[i], targets[i]) for i in where]
        alt = run_parallel(optimise_items, items, n_jobs, planner, q, braking, settings.for_plan(kind))
        for i, other in zip(where, alt):
            row = rows[i]
            if row.status == SEARCH_OK:
                take = other.status == SEARCH_OK and other.cost < row.cost
            else:
                # a time the eco family cannot meet, or above its slowest run (rolling down a descent
                # is faster than the paper family's slowest run)
                take = row.status in (SEARCH_INFEASIBLE, SEARCH_TIME_JUMP, SEARCH_EARLY)
            if take:
                rows[i], kinds[i] = other, kind
    return rows, kinds


def optimised_sections(vehicle, track, targets, n_jobs, q, braking, settings, soc_balance="subsection", rows=None):
    """The optimised SectionResults for the given running times, a record of the journey (the SOC
    balance over the journey, or a battery-electric's dwell energy; None otherwise), the raw search
    rows (given ``rows`` are used instead of searching) and the planner of every subsection (a
    ``SearchSettings.for_plan`` value); errors name the subsection."""
    if rows is None:
        rows = search_rows(vehicle, track, targets, n_jobs, q, braking, settings)
    kinds = [settings.plan] * len(rows)
    if settings.method == "eco":
        rows, kinds = eco_fallback(vehicle, track, targets, n_jobs, q, braking, settings, rows)
    items = list(zip(track.sections, targets))
    journey = balance_journey(vehicle, items, rows, settings, kinds) if soc_balance == "journey" else None
    hybrid = vehicle.hybrid_active
    carried = None
    if hybrid and soc_balance == "subsection" and any(r.status == SEARCH_SOC_LOW for r in rows):
        carried = carry_deficits(vehicle.planning_vehicle(), list(track.sections), list(targets), rows, q, braking,
                                 settings, kinds)
        rows = carried.rows
        journey = {"soc_deficits": carried.deficits}
    plans = []
    for i, ((sec, target), (_, st, p, s_cr, x, q_opt, t, f, sims)) in enumerate(zip(items, rows)):
        if st in (SEARCH_INFEASIBLE, SEARCH_EARLY, SEARCH_TIME_JUMP):
            raise InfeasibleError(infeasible_time_text(vehicle, sec, target, st, q, settings))
        if st == SEARCH_SOC_LOW:
            raise InfeasibleError(
                f"{section_label(sec)}: the battery cannot be balanced -- even charging with x = -1 ends "
                "below the starting SOC (battery.capacity_wh, its limits or the SOC window are too small; "
                'soc_balance="subsection" carries such a deficit to the next subsections)')
        if st == SEARCH_SOC_HIGH:
            raise InfeasibleError(
                f"{section_label(sec)}: the battery cannot be balanced -- even pure M/G drive (x = 1) ends "
                "above the starting SOC")
        if st != SEARCH_OK:
            raise SimulationError(f"{section_label(sec)}: the search failed (status {st})")
        soc0 = None
        if carried is not None:
            soc0 = carried.soc_starts[i]
        elif journey is not None:
            x, soc0 = journey["x"], journey["soc_starts"][i]
        if not hybrid:
            x = 0.0  # Hybrid 2's search balances a battery that is not there (its x is a placeholder)
        plans.append((sec, p, s_cr, q_opt, target, sims, x, soc0, kinds[i]))
    if vehicle.runs_on_battery:
        sections, dwell_j = battery_sections(vehicle, [plan[:6] for plan in plans], kinds)
        return sections, {"dwell_energy_j": dwell_j}, rows, kinds
    sections = [section_result(vehicle, sec, p, s_cr, q_opt, target, simulations=sims, x=x, soc0=soc0,
                               braking=kind)
                for sec, p, s_cr, q_opt, target, sims, x, soc0, kind in plans]
    return sections, journey, rows, kinds


def plans_record(settings, plans):
    """What a journey's settings record of the planner per subsection: for the eco family, which of its
    variants ran each subsection (``eco_fallback``: "eco", "eco-drops", "curve" -- the paper's family on
    the braking curves -- or "paper"); nothing for the paper's method (its records stay as they were)."""
    return {"plans": list(plans)} if settings.method == "eco" else {}
