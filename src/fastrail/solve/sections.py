"""One subsection at a time: a recorded run wrapped as a SectionResult, the time-optimal rows, the
worker that optimises a chunk of subsections and the parallel map over chunks."""


import threading
from typing import NamedTuple

import numpy as np

from ..errors import InfeasibleError, SimulationError
from ..kernels import layout as L
from ..kernels.params import HybridParams
from ..kernels.powertrain import mg_for_battery
from ..kernels.codes import (
    OK,
    SEARCH_NO_CANDIDATE,
    SEARCH_OK,
    SEARCH_SOC_LOW,
    STALL,
    STATUS_NAMES,
    STEP_CAP,
)
from ..kernels.pack import max_steps_for, pack_limits, pack_vehicle
from ..kernels.pack_braking import p_ceil_for, packed_section
from ..kernels.search import optimise_braking, optimise_section_fallback, optimise_section_paper
from ..kernels.entry import simulate_call
from ..kernels.section import NO_COAST, run
from ..results import SectionResult, Trajectory
from ..vehicles import electric as el
from ..vehicles.tractive_effort import DieselTractiveEffortVehicle
from .inputs import section_label


def simulation_failed(sec, status, what):
    """A run that did not arrive: too weak a vehicle is the user's input, an overrun our bug."""
    if status in (STALL, STEP_CAP):
        raise InfeasibleError(
            f"{section_label(sec)}: {what}: {STATUS_NAMES[status]} -- the vehicle does not reach the station "
            f"within {max_steps_for(sec)} s (a mean speed below 0.25 m/s): traction barely above resistance "
            "and gradient, or speed limits too low for it")
    raise SimulationError(f"{section_label(sec)}: {what}: {STATUS_NAMES[status]}")

def idle_fuel_rate_kg_s(vehicle):
    """Fuel flow of the whole vehicle standing with the engines idling [kg/s] (0 for simple).

    A hybrid stands SOC-neutral: the idling engine drives the M/G to feed the electrical
    auxiliaries too (mode 4 at standstill), so the dwell leaves every subsection's balance alone.
    """
    if vehicle.cost_is_energy:
        return 0.0
    veh = pack_vehicle(vehicle)
    if isinstance(vehicle, (el.DieselElectricVehicle, DieselTractiveEffortVehicle)):
        # the generator set feeding the electrical auxiliaries (idle without them); a diesel
        # tractive-effort vehicle's engine driving its auxiliaries, from the same table over power
        table = veh.genset_fuel_kg_s
        return float(np.interp(vehicle.aux_power_w, np.arange(table.size) / veh.drive.genset_inv_step_1_w, table))
    eng, mg = veh.engine, veh.mg
    w = eng.idle_speed_rad_s
    p_shaft = eng.aux_power_w
    if isinstance(veh, HybridParams):
        p_mg = mg_for_battery(0.0, w, mg)
        p_shaft += -p_mg / (mg.clutch_engine_efficiency * mg.clutch_mg_efficiency)
    p_e = p_shaft / (1.0 - eng.aux_cooling_share)
    return vehicle.n_units * eng.fuel_k_kg_j * (p_e + (eng.friction_nm + eng.friction_nm_s_rad * w) * w)

_RECORDS = threading.local()


def _record_buffer(n):
    """A record of at least ``n`` steps, reused by this thread: allocating the whole step cap on every
    call cost several times the run itself (a 4 km subsection's cap is 3 MB). It is never cleared: a
    run writes every row of each step it records, and only those columns are read."""
    rec = getattr(_RECORDS, "rec", None)
    if rec is None or rec.shape[1] < n:
        rec = np.empty((L.NREC, n))
        _RECORDS.rec = rec
    return rec


def record_run(veh, psec, section, p_va, s_cr, q, x, soc0, electric=False, battery=False):
    n = max_steps_for(section)
    rec = _record_buffer(n)
    r = simulate_call(veh, psec, section.length_m, p_va, s_cr, q, x, soc0, n, rec)
    if r.status != OK:
        simulation_failed(section, r.status, f"the run at p_va={p_va:g}, s_cr={min(s_cr, section.length_m):g} m")
    traj = Trajectory.from_record(rec, r.steps, r.time_s, r.s_end_m, hybrid=isinstance(veh, HybridParams),
                                  electric=electric, battery=battery)  # copies the columns it takes
    return r.time_s, r.cost, r.traction_work_j, r.braking_work_j, traj, r.soc_end, r.recuperated_j


def section_result(vehicle, section, p_va, s_cr, q, target, simulations=1, x=0.0, soc0=None, braking="paper"):
    veh = pack_vehicle(vehicle)
    psec = packed_section(section, vehicle, braking, q)
    battery = vehicle.has_battery
    if soc0 is None:
        soc0 = vehicle.battery.soc_start if battery else float("nan")
    electric = vehicle.is_electric
    bev = vehicle.runs_on_battery
    t, cost, wt, wb, traj, soc_end, e_rec = record_run(veh, psec, section, p_va, s_cr, q, x,
                                                    soc0 if battery else 0.5, electric=electric, battery=bev)
    simple = vehicle.cost_is_energy
    fuel_kg = 0.0 if simple else cost
    energy_j = cost if simple else cost * vehicle.engine.fuel_lhv_j_kg
    extra = {}
    if electric:
        traction = vehicle.traction if bev else vehicle
        extra = dict(traction_energy_j=float(wt / traction.efficiency), aux_energy_j=float(traction.aux_power_w * t),
                     electric_brake_work_j=float(np.sum(traj.electric_brake_force_n * traj.ds_m)))
    return SectionResult(
        index=section.index, origin=section.origin, destination=section.destination,
        p_va=float(p_va), s_cr_m=float(min(s_cr, section.length_m)), time_s=float(t),
        target_time_s=float("nan") if target is None else float(target),
        distance_m=float(traj.s_end_m), fuel_kg=float(fuel_kg), energy_j=float(energy_j),
        traction_work_j=float(wt), braking_work_j=float(wb),
        fuel_density_kg_l=None if simple else vehicle.fuel_density_kg_l, trajectory=traj,
        x=float(x), q=float(q), soc_start=float(soc0),
        soc_end=float(soc_end) if battery else float("nan"),
        recuperated_j=float(e_rec), simulations=int(simulations), **extra,
    )

def battery_sections(vehicle, rows, braking="paper"):
    """A battery-electric journey's sections and dwell energy [J] from per-subsection plans ``rows`` =
    (section, p_va, s_cr, q, target, simulations): the SOC carried from run to run and through the dwell (the auxiliaries
    draw on the battery while standing), reset to ``battery.soc_start`` at each terminus (charged
    there: the start of the forth and of the back journey). InfeasibleError where the SOC reaches
    its floor, naming the subsection and the position. ``braking``: the section kind of every run, or
    one per row (``solve.journey.eco_fallback`` chooses per subsection)."""
    from ..kernels.powertrain import battery_current

    bat = vehicle.battery
    aux = vehicle.aux_power_w
    soc = bat.soc_start
    sections = []
    dwell_j = 0.0
    prev_dir = None
    kinds = [braking] * len(rows) if isinstance(braking, str) else list(braking)
    for (sec, p, s_cr, q, target, sims), kind in zip(rows, kinds):
        if sec.direction != prev_dir:
            soc = bat.soc_start  # charged at the terminus
        prev_dir = sec.direction
        res = section_result(vehicle, sec, p, s_cr, q, target, simulations=sims, soc0=soc, braking=kind)
        tr = res.trajectory
        low = np.nonzero(np.append(tr.soc, res.soc_end) < bat.soc_min - 1e-12)[0]
        if low.size:
            k = int(low[0])
            x = float(tr.s_m[k]) if k < len(tr) else float(tr.s_end_m)
            raise InfeasibleError(
                f"{section_label(sec)}: the battery reaches its SOC floor {bat.soc_min:g} at {x:.0f} m from "
                f"{sec.origin} ({tr.t_s[min(k, len(tr) - 1)]:.0f} s into the run; the run started at SOC "
                f"{res.soc_start:.3f}): the journey cannot be completed on the battery")
        sections.append(res)
        soc = res.soc_end
        if sec.dwell_after_s > 0.0:
            u0 = bat.ocv(soc)
            i = battery_current(aux, u0, bat.resistance_ohm)
            soc -= i * sec.dwell_after_s / bat.capacity_as
            dwell_j += u0 * i * sec.dwell_after_s
            if soc < bat.soc_min:
                raise InfeasibleError(f"{section_label(sec)}: the battery reaches its SOC floor {bat.soc_min:g} "
                                      f"standing at {sec.destination}")
    return sections, dwell_j


def fastest_rows(vehicle, track, q=1.0, braking="paper"):
    """(running time [s], fuel [kg]) of every subsection's time-optimal run, without records.

    A hybrid's time-optimal run is purely diesel-driven.
    """
    run_as = vehicle.fastest_vehicle()
    veh = pack_vehicle(run_as)
    rows = []
    for sec in track.sections:
        r = run(veh, packed_section(sec, run_as, braking, q), sec.length_m, 1.0, NO_COAST, q, 0.0, 0.5,
                max_steps_for(sec))
        if r.status != OK:
            simulation_failed(sec, r.status, "the time-optimal run")
        rows.append((r.time_s, r.cost))
    return rows

class SectionPlan(NamedTuple):
    """The search's plan of one subsection (a row of :func:`search_rows`)."""

    index: int
    status: int  # codes.SEARCH_*
    p_va: float
    s_cr_m: float
    x: float
    q: float
    time_s: float
    cost: float  # fuel [kg] or energy [J] by vehicle family (``kernels.params``)
    simulations: int


def optimise_chunk(vehicle, sections, targets, q, braking, settings, soc0=None, soc_goal=None):
    """Worker: optimise some subsections. Returns a :class:`SectionPlan` per subsection.

    A hybrid starts each at ``soc0`` (default ``battery.soc_start``) and balances it to ``soc_goal``
    (default: its start)."""
    veh = pack_vehicle(vehicle)
    hybrid = vehicle.hybrid_active
    if soc0 is None:
        soc0 = vehicle.battery.soc_start if hybrid else 0.5
    goal = -1.0 if soc_goal is None else float(soc_goal)
    out = []
    for sec, target in zip(sections, targets):
        psec = packed_section(sec, vehicle, settings.plan, q)
        lim = pack_limits(settings, max_steps_for(sec), p_ceil=p_ceil_for(psec))
        if braking:
            # the paper's search alone at every q first (fallback None), and again with the fallbacks only
            # where one q met the time with no candidate: a line that never needs them never compiles them
            r = optimise_braking(veh, psec, sec.length_m, target, soc0, lim, goal, None)
            if r.status == SEARCH_NO_CANDIDATE:
                r = optimise_braking(veh, psec, sec.length_m, target, soc0, lim, goal, True)
            q_opt = r.q
        else:
            # the paper's search, and the fallbacks only where it meets the time with no candidate: called
            # apart so that a line that never needs them never compiles them (optimise_section = both)
            r = optimise_section_paper(veh, psec, sec.length_m, q, target, soc0, hybrid, lim, goal)
            if r.status == SEARCH_NO_CANDIDATE:
                r = optimise_section_fallback(veh, psec, sec.length_m, q, target, soc0, hybrid, lim, goal, r)
            q_opt = q
        out.append(SectionPlan(sec.index, int(r.status), float(r.p_va), float(r.s_cr_m), float(r.x), float(q_opt),
                               float(r.time_s), float(r.cost), int(r.simulations)))
    return out


class Carried(NamedTuple):
    """:func:`carry_deficits`: the plans, the SOC each subsection starts at and the deficits."""

    rows: list  # SectionPlan per subsection
    soc_starts: list
    deficits: list  # (subsection index, SOC at its start, SOC at its end) where it could not balance


def carry_deficits(vehicle, sections, targets, rows, q, braking, settings, plans=None):
    """The rule for a hybrid whose battery cannot be balanced on a subsection (``soc_balance=
    "subsection"``; a long climb, where even the most charging, x = -1, ends below the start).

    That subsection runs at x = -1 (its running time met, the plan of the search's last candidate)
    and ends with a deficit; the SOC is carried, and each following subsection, in journey order,
    starts at the SOC the previous one left and balances back to ``battery.soc_start`` where it can
    (the deficit is recovered, e.g. on the descents of the way back), else runs at x = -1 in turn.
    Subsections that balance on their own keep their plans. The deficits are listed per subsection;
    the journey balances if a later subsection recovers them. Returns a :class:`Carried`."""
    veh = pack_vehicle(vehicle)
    start = vehicle.battery.soc_start
    soc = start
    out, soc_starts, deficits = [], [], []
    plans = plans or [settings.plan] * len(rows)
    for sec, target, row, plan in zip(sections, targets, rows, plans):
        if soc != start:
            row = optimise_chunk(vehicle, [sec], [target], q, braking, settings.for_plan(plan), soc0=soc,
                                 soc_goal=start)[0]
        soc_starts.append(soc)
        if row.status == SEARCH_SOC_LOW:
            r = run(veh, packed_section(sec, vehicle, plan, row.q), sec.length_m, row.p_va, row.s_cr_m,
                    row.q, -1.0, soc, max_steps_for(sec))
            deficits.append((sec.index, soc, float(r.soc_end)))
            row = row._replace(status=SEARCH_OK, x=-1.0, cost=float(r.cost))
            soc = float(r.soc_end)
        elif row.status == SEARCH_OK:
            soc = start
        out.append(row)
    return Carried(out, soc_starts, deficits)


def run_parallel(fn, items, n_jobs, *args):
    """Run ``fn(chunk, *args)`` over ``items``, one item a chunk; results in item order.

    On threads: the searches are compiled kernels that release the GIL (~90 % of a journey), so two
    threads share the work as two processes would, without starting workers that import fastrail and
    load the kernels (~2 s, longer than a whole warm Table I) or pickling every result back. One task
    per item on a standard-library pool: a thread takes the next subsection when it is free, so
    long ones do not hold back a fixed share (interleaved halves of the Maintalbahn took 12 and 16 ms),
    and joblib's threading backend cost ~6 ms a call, a fifth of a warm Table I."""
    from concurrent.futures import ThreadPoolExecutor

    items = list(items)
    jobs = len(items) if n_jobs == -1 else min(n_jobs, len(items))
    if max(jobs, 1) == 1:
        merged = fn(items, *args)
    else:
        pool = ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="fastrail")
        try:
            futures = [pool.submit(fn, [item], *args) for item in items]
            merged = [r for f in futures for r in f.result()]
        except BaseException:
            # an error or Ctrl-C: the items not started are dropped, the running ones end on their own
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()
    return sorted(merged, key=lambda r: r[0])


def optimise_items(chunk, vehicle, q, braking, settings):
    return optimise_chunk(vehicle, [c[0] for c in chunk], [c[1] for c in chunk], q, braking, settings)

def search_rows(vehicle, track, targets, n_jobs, q, braking, settings):
    """Raw search rows (:class:`SectionPlan`) per subsection."""
    items = list(zip(track.sections, targets))
    return run_parallel(optimise_items, items, n_jobs, vehicle.planning_vehicle(), q, braking, settings)
