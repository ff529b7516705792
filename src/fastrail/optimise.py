"""The Python API of runs and journeys: validate, pack, call the kernels, wrap the results.

* :func:`evaluate_section` -- one planner evaluation of one subsection;
* :func:`time_optimal` -- full traction, cruise at the limit, full braking, no coasting;
* :func:`optimise` -- each subsection's time-optimal running time x (1 + reserve), s_cr by
  bisection for the time and p_va by golden section for minimum fuel (paper eq. 7), the
  subsections in parallel with joblib.
"""

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import validation as val
from .codes import (
    OK,
    STALL,
    STEP_CAP,
    SEARCH_EARLY,
    SEARCH_INFEASIBLE,
    SEARCH_OK,
    SEARCH_SOC_HIGH,
    SEARCH_SOC_LOW,
    STATUS_NAMES,
)
from .errors import FastrailError, InfeasibleError, SimulationError
from .kernels import layout as L
from .kernels.params import HybridParams, SimpleParams
from .hybrid import HybridVehicle
from .kernels.search import optimise_braking, optimise_section, solve_cruise_end
from .kernels.section import NO_COAST, run, simulate
from .packing import max_steps_for, pack_limits, pack_section, pack_vehicle
from .results import JourneyResult, SectionResult, Trajectory
from .track import Track, load_track
from .vehicle import HydroMechanicVehicle, SimpleVehicle, load_vehicle
from . import electric as el


@dataclass(frozen=True)
class SearchSettings:
    """Tolerances of the searches (defaults documented; all in SI).

    Parameters
    ----------
    p_tol : float
        Width of the final golden-section bracket on p_va [-].
    time_tol_s : float
        The bisection on s_cr stops when |time - target| <= this [s] ...
    s_cr_tol_m : float
        ... or when its bracket is narrower than this [m].
    max_iter : int
        Cap on the iterations of every bisection and golden-section loop.
    p_floor : float
        The lowest p_va (and braking factor q) searched [-].
    q_tol : float
        Width of the final golden-section bracket on q (Hybrid 2) [-].
    soc_tol : float
        The search on x stops when |SOC_end - SOC_start| <= this [-].
    """

    p_tol: float = 1e-4
    time_tol_s: float = 1e-3
    s_cr_tol_m: float = 1e-6
    max_iter: int = 100
    p_floor: float = 0.05
    q_tol: float = 1e-3
    soc_tol: float = 1e-5

    def __post_init__(self):
        val.number("settings.p_tol", self.p_tol, 1e-9, 0.1)
        val.number("settings.q_tol", self.q_tol, 1e-9, 0.1)
        val.number("settings.soc_tol", self.soc_tol, 1e-12, 1e-3)
        val.number("settings.time_tol_s", self.time_tol_s, 1e-9, 10.0)
        val.number("settings.s_cr_tol_m", self.s_cr_tol_m, 1e-12, 100.0)
        val.integer("settings.max_iter", self.max_iter, 5, 10_000)
        val.number("settings.p_floor", self.p_floor, 0.001, 0.9)


DEFAULT_SETTINGS = SearchSettings()


def _vehicle(vehicle):
    veh = load_vehicle(vehicle) if isinstance(vehicle, (str, bytes)) or hasattr(vehicle, "__fspath__") else vehicle
    if not isinstance(veh, (HydroMechanicVehicle, SimpleVehicle, HybridVehicle)) and not el.is_electric(veh):
        raise FastrailError(f"vehicle must be a name, a path or a fastrail vehicle, got {type(vehicle).__name__}")
    return veh


def _track(track):
    trk = load_track(track) if isinstance(track, (str, bytes)) or hasattr(track, "__fspath__") else track
    if not isinstance(trk, Track):
        raise FastrailError(f"track must be a name, a path or a fastrail.Track, got {type(track).__name__}")
    return trk


def _settings(settings):
    if settings is None:
        return DEFAULT_SETTINGS
    if not isinstance(settings, SearchSettings):
        raise FastrailError("settings must be a fastrail.SearchSettings")
    return settings


def _n_jobs(n_jobs):
    if n_jobs == -1:
        return -1
    return val.integer("n_jobs", n_jobs, 1, 1024)


def _section_label(sec):
    return f"subsection {sec.index} ({sec.origin} -> {sec.destination})"


def _simulation_failed(sec, status, what):
    """A run that did not arrive: too weak a vehicle is the user's input, an overrun our bug."""
    if status in (STALL, STEP_CAP):
        raise InfeasibleError(
            f"{_section_label(sec)}: {what}: {STATUS_NAMES[status]} -- the vehicle does not reach the station "
            f"within {max_steps_for(sec)} s (a mean speed below 0.25 m/s): traction barely above resistance "
            "and gradient, or speed limits too low for it")
    raise SimulationError(f"{_section_label(sec)}: {what}: {STATUS_NAMES[status]}")


def idle_fuel_rate_kg_s(vehicle):
    """Fuel flow of the whole vehicle standing with the engines idling [kg/s] (0 for simple).

    A hybrid stands SOC-neutral: the idling engine drives the M/G to feed the electrical
    auxiliaries too (mode 4 at standstill), so the dwell leaves every subsection's balance alone.
    """
    if el.energy_is_cost(vehicle):
        return 0.0
    veh = pack_vehicle(vehicle)
    if isinstance(vehicle, el.DieselElectricVehicle):
        # the generator set feeding the electrical auxiliaries (idle without them)
        table = veh.genset_fuel_kg_s
        return float(np.interp(vehicle.aux_power_w, np.arange(table.size) / veh.drive.genset_inv_step_1_w, table))
    eng, mg = veh.engine, veh.mg
    w = eng.idle_speed_rad_s
    p_shaft = eng.aux_power_w
    if isinstance(veh, HybridParams):
        from .kernels.powertrain import mg_for_battery

        p_mg = mg_for_battery(0.0, w, mg)
        p_shaft += -p_mg / (mg.clutch_engine_efficiency * mg.clutch_mg_efficiency)
    p_e = p_shaft / (1.0 - eng.aux_cooling_share)
    return vehicle.n_units * eng.fuel_k_kg_j * (p_e + (eng.friction_nm + eng.friction_nm_s_rad * w) * w)


def check_climbable(vehicle, section):
    """Refuse a subsection with an uphill the vehicle cannot start on (names the gradient)."""
    veh = pack_vehicle(vehicle)
    body = veh.body
    if isinstance(veh, SimpleParams):
        f_start = veh.drive.force_max_n
    else:
        # the converter's turbine torque at rest in first gear
        f_start = min(body.adhesion_force_max_n,
                      body.n_units * veh.converter_turbine_torque_nm[0] * veh.gear_wheel_force[0])
    f_roll = body.res_const_n
    steepest = float(section.grade.max())
    if steepest <= 0.0:
        return
    sin_g = steepest / math.sqrt(1.0 + steepest * steepest)
    if f_start <= f_roll + vehicle.mass_kg * body.gravity_m_s2 * sin_g:
        x = float(section.grade_x_m[int(np.argmax(section.grade))])
        limit = (f_start - f_roll) / (vehicle.mass_kg * body.gravity_m_s2)
        raise InfeasibleError(
            f"{_section_label(section)}: the uphill of {1000 * steepest:.1f} permille from {x:.0f} m is too "
            f"steep for the vehicle to start on; gradients must stay below {1000 * limit:.1f} permille"
        )


def _record(veh, psec, section, p_va, s_cr, q, x, soc0, electric=False, battery=False):
    n = max_steps_for(section)
    rec = np.zeros((L.NREC, n))
    r = simulate(veh, psec, section.length_m, p_va, s_cr, q, x, soc0, n, rec)
    if r.status != OK:
        _simulation_failed(section, r.status, f"the run at p_va={p_va:g}, s_cr={min(s_cr, section.length_m):g} m")
    traj = Trajectory.from_record(rec, r.steps, r.time_s, r.s_end_m, hybrid=isinstance(veh, HybridParams),
                                  electric=electric, battery=battery)
    return r.time_s, r.cost, r.traction_work_j, r.braking_work_j, traj, r.soc_end, r.recuperated_j


def _hybrid_active(vehicle):
    return isinstance(vehicle, HybridVehicle) and vehicle.mg_enabled


def _has_battery(vehicle):
    return _hybrid_active(vehicle) or isinstance(vehicle, el.BatteryElectricVehicle)


def _section_result(vehicle, section, p_va, s_cr, q, target, simulations=1, x=0.0, soc0=None):
    veh = pack_vehicle(vehicle)
    psec = pack_section(section)
    battery = _has_battery(vehicle)
    if soc0 is None:
        soc0 = vehicle.battery.soc_start if battery else float("nan")
    electric = el.is_electric(vehicle)
    bev = isinstance(vehicle, el.BatteryElectricVehicle)
    t, cost, wt, wb, traj, soc_end, e_rec = _record(veh, psec, section, p_va, s_cr, q, x,
                                                    soc0 if battery else 0.5, electric=electric, battery=bev)
    simple = el.energy_is_cost(vehicle)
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


def _check_p(p_va):
    return val.number("p_va", p_va, 0.0, 1.0, lo_open=True)


def _check_xq(vehicle, x, q):
    x = val.number("x", x, -1.0, 1.0)
    q = val.number("q", q, 0.0, 1.0, lo_open=True)
    if x != 0.0 and not _hybrid_active(vehicle):
        raise FastrailError(f"x = {x:g}: the boosting factor needs a hybrid vehicle; {vehicle.name} has no "
                            "motor/generator (allowed: x = 0)")
    return x, q


def evaluate_section(vehicle, track, index, p_va, target_time_s=None, x=0.0, q=1.0, settings=None):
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
        Desired-speed fraction in (0, 1]: v_d = p_va v_max [-].
    target_time_s : float, optional
        Running time to meet by the cruise end s_cr [s]; None: no coasting.
    x : float
        Boosting factor of eq. (9) in [-1, 1], hybrid only [-].
    q : float
        Braking-force factor in (0, 1]: F_b = q F_b,max [-].
    settings : SearchSettings, optional
        Tolerances of the bisection (default ``SearchSettings()``).

    Returns
    -------
    SectionResult
    """
    vehicle, track = _vehicle(vehicle), _track(track)
    settings = _settings(settings)
    n = len(track.sections)
    index = val.integer("index", index, 0, n - 1)
    p_va = _check_p(p_va)
    x, q = _check_xq(vehicle, x, q)
    section = track.sections[index]
    check_climbable(vehicle, section)
    if target_time_s is None:
        return _section_result(vehicle, section, p_va, NO_COAST, q, None, x=x)
    target = val.number("target_time_s", target_time_s, 0.0, 1e7, lo_open=True)
    veh, psec = pack_vehicle(vehicle), pack_section(section)
    r = solve_cruise_end(veh, psec, section.length_m, p_va, q, target, pack_limits(settings, max_steps_for(section)))
    st, s_cr, t, sims = r.status, r.s_cr_m, r.time_s, r.simulations
    if st == SEARCH_INFEASIBLE:
        raise InfeasibleError(
            f"{_section_label(section)}: target_time_s = {target:g} s cannot be met at p_va = {p_va:g}; "
            f"the run without coasting takes {t:.2f} s (raise p_va or the target)"
        )
    if st == SEARCH_EARLY:
        raise InfeasibleError(
            f"{_section_label(section)}: target_time_s = {target:g} s is longer than coasting right after "
            f"the acceleration at p_va = {p_va:g} ({t:.2f} s); lower p_va or the target"
        )
    if st != SEARCH_OK:
        raise SimulationError(f"{_section_label(section)}: simulation failed while solving s_cr")
    return _section_result(vehicle, section, p_va, s_cr, q, target, simulations=sims, x=x)


def _dwell(vehicle, track):
    """(dwell per subsection, fuel, energy, auxiliaries' energy) of the standing at the stops.

    Electric traction stands with its auxiliaries on (a battery-electric's come from the battery:
    see :func:`_battery_sections`, which books them itself).
    """
    dwell = tuple(s.dwell_after_s for s in track.sections)
    rate = idle_fuel_rate_kg_s(vehicle)
    fuel = rate * sum(dwell)
    aux = getattr(vehicle, "aux_power_w", 0.0) * sum(dwell) if el.is_electric(vehicle) else 0.0
    if el.energy_is_cost(vehicle):
        energy = aux
    else:
        energy = fuel * vehicle.engine.fuel_lhv_j_kg
    return dwell, fuel, energy, aux


def _to_json(obj):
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


def _journey(kind, vehicle, track, sections, settings, standing_vehicle=None, dwell_energy_j=None):
    dwell, dwell_fuel, dwell_energy, dwell_aux = _dwell(standing_vehicle or vehicle, track)
    if dwell_energy_j is not None:
        dwell_energy = dwell_energy_j
    simple = el.energy_is_cost(vehicle)
    return JourneyResult(
        kind=kind, vehicle_name=vehicle.name, track_name=track.name, sections=tuple(sections),
        dwell_s=dwell, dwell_fuel_kg=float(dwell_fuel), dwell_energy_j=float(dwell_energy),
        fuel_density_kg_l=None if simple else vehicle.fuel_density_kg_l, settings=settings,
        vehicle_json=_to_json(vehicle), track_json=_to_json(track), dwell_aux_j=float(dwell_aux),
    )


def _validate_journey(vehicle, track):
    for sec in track.sections:
        check_climbable(vehicle, sec)


def time_optimal(vehicle, track, q=1.0):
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

    Returns
    -------
    JourneyResult
    """
    vehicle, track = _vehicle(vehicle), _track(track)
    q = val.number("q", q, 0.0, 1.0, lo_open=True)
    _validate_journey(vehicle, track)
    if isinstance(vehicle, el.BatteryElectricVehicle):
        rows = [(sec, 1.0, NO_COAST, q, None, 1) for sec in track.sections]
        sections, dwell_j = _battery_sections(vehicle, rows)
        return _journey("time-optimal", vehicle, track, sections, {"q": q}, dwell_energy_j=dwell_j)
    # a hybrid's time-optimal run is purely diesel-driven (the paper's 97.6 l row): M/G off
    run_as = vehicle.replace(mg_enabled=False) if isinstance(vehicle, HybridVehicle) else vehicle
    sections = [_section_result(run_as, sec, 1.0, NO_COAST, q, None) for sec in track.sections]
    return _journey("time-optimal", vehicle, track, sections, {"q": q}, standing_vehicle=run_as)


def _battery_sections(vehicle, rows):
    """A battery-electric journey's sections and dwell energy [J] from per-subsection plans ``rows`` =
    (section, p_va, s_cr, q, target, simulations): the SOC carried from run to run and through the dwell (the auxiliaries
    draw on the battery while standing), reset to ``battery.soc_start`` at each terminus (charged
    there: the start of the forth and of the back journey). InfeasibleError where the SOC reaches
    its floor, naming the subsection and the position."""
    from .kernels.powertrain import battery_current

    bat = vehicle.battery
    aux = vehicle.aux_power_w
    soc = bat.soc_start
    sections = []
    dwell_j = 0.0
    prev_dir = None
    for sec, p, s_cr, q, target, sims in rows:
        if sec.direction != prev_dir:
            soc = bat.soc_start  # charged at the terminus
        prev_dir = sec.direction
        res = _section_result(vehicle, sec, p, s_cr, q, target, simulations=sims, soc0=soc)
        tr = res.trajectory
        low = np.nonzero(np.append(tr.soc, res.soc_end) < bat.soc_min - 1e-12)[0]
        if low.size:
            k = int(low[0])
            x = float(tr.s_m[k]) if k < len(tr) else float(tr.s_end_m)
            raise InfeasibleError(
                f"{_section_label(sec)}: the battery reaches its SOC floor {bat.soc_min:g} at {x:.0f} m from "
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
                raise InfeasibleError(f"{_section_label(sec)}: the battery reaches its SOC floor {bat.soc_min:g} "
                                      f"standing at {sec.destination}")
    return sections, dwell_j


def _planning_vehicle(vehicle):
    """The vehicle the searches run on: a battery-electric's electric twin (same trajectory; the
    battery only changes the cost through its losses)."""
    return vehicle.as_electric() if isinstance(vehicle, el.BatteryElectricVehicle) else vehicle


def _fastest_rows(vehicle, track, q=1.0):
    """(running time [s], fuel [kg]) of every subsection's time-optimal run, without records.

    A hybrid's time-optimal run is purely diesel-driven.
    """
    run_as = vehicle.replace(mg_enabled=False) if isinstance(vehicle, HybridVehicle) else vehicle
    veh = pack_vehicle(run_as)
    rows = []
    for sec in track.sections:
        r = run(veh, pack_section(sec), sec.length_m, 1.0, NO_COAST, q, 0.0, 0.5, max_steps_for(sec))
        if r.status != OK:
            _simulation_failed(sec, r.status, "the time-optimal run")
        rows.append((r.time_s, r.cost))
    return rows


def running_time_targets(vehicle, track, reserve=0.10, q=1.0, running_times_s=None):
    """The running time of every subsection for :func:`optimise` [s]: the time-optimal time x
    (1 + ``reserve``) -- the diesel's for a hybrid, as in the paper -- or ``running_times_s``."""
    timing_vehicle = vehicle.diesel if isinstance(vehicle, HybridVehicle) else _planning_vehicle(vehicle)
    fastest = _fastest_rows(timing_vehicle, track, q)
    if running_times_s is None:
        return [t * (1.0 + reserve) for t, _ in fastest]
    times = val.array("running_times_s", running_times_s, 0.0, 1e7, lo_open=True)
    if times.size != len(track.sections):
        raise FastrailError(f"running_times_s needs one time per subsection ({len(track.sections)}), "
                            f"got {times.size}")
    for sec, (t_min, _), t in zip(track.sections, fastest, times):
        if t < t_min:
            raise InfeasibleError(f"{_section_label(sec)}: running_times_s[{sec.index}] = {t:.2f} s is below "
                                  f"the minimum running time {t_min:.2f} s")
    return [float(t) for t in times]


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


def _optimise_chunk(vehicle, sections, targets, q, braking, settings):
    """Worker: optimise some subsections. Returns a :class:`SectionPlan` per subsection."""
    veh = pack_vehicle(vehicle)
    hybrid = _hybrid_active(vehicle)
    soc0 = vehicle.battery.soc_start if hybrid else 0.5
    out = []
    for sec, target in zip(sections, targets):
        psec, lim = pack_section(sec), pack_limits(settings, max_steps_for(sec))
        if braking:
            r = optimise_braking(veh, psec, sec.length_m, target, soc0, lim)
            q_opt = r.q
        else:
            r = optimise_section(veh, psec, sec.length_m, q, target, soc0, hybrid, lim)
            q_opt = q
        out.append(SectionPlan(sec.index, int(r.status), float(r.p_va), float(r.s_cr_m), float(r.x), float(q_opt),
                               float(r.time_s), float(r.cost), int(r.simulations)))
    return out


def _run_parallel(fn, items, n_jobs, *args):
    """Run ``fn(chunk, *args)`` over interleaved chunks of ``items``; results in item order."""
    from joblib import Parallel, delayed

    jobs = len(items) if n_jobs == -1 else min(n_jobs, len(items))
    jobs = max(jobs, 1)
    chunks = [items[i::jobs] for i in range(jobs)]
    if jobs == 1:
        parts = [fn(chunks[0], *args)]
    else:
        parts = Parallel(n_jobs=jobs, backend="loky")(delayed(fn)(c, *args) for c in chunks)
    merged = [r for part in parts for r in part]
    return sorted(merged, key=lambda r: r[0])


def _optimise_items(chunk, vehicle, q, braking, settings):
    return _optimise_chunk(vehicle, [c[0] for c in chunk], [c[1] for c in chunk], q, braking, settings)


def optimise(vehicle, track, reserve=0.10, n_jobs=2, settings=None, q=1.0, optimise_braking=False,
             running_times_s=None, allocation="uniform", total_time_s=None, windows=None,
             strategy="constant", soc_balance="subsection"):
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
        (0.10 = 10 %) [-].
    n_jobs : int
        Parallel joblib workers (-1: one per subsection).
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
        (equivalent consumption minimisation, see :mod:`fastrail.energy_management`).
    soc_balance : str
        Hybrid only: ``"subsection"`` (SOC_end = SOC_start on every subsection, the paper's) or
        ``"journey"`` (one strategy parameter for the whole journey, SOC carried from subsection
        to subsection and balanced at the journey's end; trajectories from the per-subsection
        optimisation).

    Returns
    -------
    JourneyResult
    """
    from .energy_management import with_strategy

    vehicle, track = _vehicle(vehicle), _track(track)
    vehicle = with_strategy(vehicle, strategy, soc_balance)
    reserve = val.number("reserve", reserve, 0.0, 10.0)
    n_jobs = _n_jobs(n_jobs)
    settings = _settings(settings)
    q = val.number("q", q, 0.0, 1.0, lo_open=True)
    if not isinstance(optimise_braking, bool):
        raise FastrailError(f"optimise_braking must be True or False, got {optimise_braking!r}")
    hybrid = _hybrid_active(vehicle)
    regen = isinstance(vehicle, (el.ElectricVehicle, el.BatteryElectricVehicle))
    if optimise_braking and not (hybrid or regen):
        raise FastrailError("optimise_braking needs a hybrid vehicle with its M/G enabled or an electric vehicle with "
                            "regenerative braking (it trades braking force for recuperation)")
    allocation = _allocation_name(allocation, windows)
    _validate_journey(vehicle, track)
    if allocation == "optimal":
        from .allocation import allocate_time

        return allocate_time(vehicle, track, total_time_s=total_time_s, windows=windows, reserve=reserve,
                             n_jobs=n_jobs, settings=settings, q=q, optimise_braking=optimise_braking,
                             running_times_s=running_times_s, soc_balance=soc_balance).optimal
    targets = running_time_targets(vehicle, track, reserve, q, running_times_s)
    if total_time_s is not None:
        targets = uniform_targets(vehicle, track, total_time_s, q)
    sections, record, _ = optimised_sections(vehicle, track, targets, n_jobs, q, optimise_braking, settings,
                                             soc_balance)
    settings_d = {"reserve": reserve, "q": q, "optimise_braking": optimise_braking, "allocation": "uniform",
                  "running_times_s": None if running_times_s is None and total_time_s is None else targets,
                  **dataclasses.asdict(settings)}
    return journey_of(vehicle, track, sections, settings_d, optimise_braking, soc_balance, record)


def journey_of(vehicle, track, sections, settings_d, optimise_braking, soc_balance, record):
    """The JourneyResult of optimised sections, with the record of :func:`optimised_sections`."""
    settings_d = {**settings_d, **hybrid_settings(vehicle, soc_balance, record)}
    dwell_j = record.get("dwell_energy_j") if isinstance(vehicle, el.BatteryElectricVehicle) else None
    return _journey(journey_kind(vehicle, optimise_braking, soc_balance), vehicle, track, sections, settings_d,
                    dwell_energy_j=dwell_j)


def journey_kind(vehicle, optimise_braking, soc_balance="subsection"):
    """``fuel-optimised``, ``hybrid-1``/``hybrid-2``, with ``-<strategy>-<balance>`` unless the paper's."""
    if not _hybrid_active(vehicle):
        return "fuel-optimised"
    kind = "hybrid-2" if optimise_braking else "hybrid-1"
    if (vehicle.strategy, soc_balance) != ("constant", "subsection"):
        kind = f"{kind}-{vehicle.strategy}-{soc_balance}"
    return kind


def hybrid_settings(vehicle, soc_balance, journey):
    """The energy-management entries of a journey's settings (none for other vehicles)."""
    if not _hybrid_active(vehicle):
        return {}
    out = {"strategy": vehicle.strategy, "soc_balance": soc_balance}
    if journey is not None:
        out.update(journey_x=journey["x"], journey_simulations=journey["simulations"])
    return out


def _allocation_name(allocation, windows):
    if allocation not in ("uniform", "optimal"):
        raise FastrailError(f"allocation must be 'uniform' or 'optimal', got {allocation!r}")
    if windows is not None and allocation != "optimal":
        raise FastrailError("windows (arrival windows at stations) need allocation='optimal'")
    return allocation


def uniform_targets(vehicle, track, total_time_s, q=1.0):
    """Running times with one common reserve so that they add up to ``total_time_s`` [s]."""
    fastest = running_time_targets(vehicle, track, 0.0, q)
    t_min = sum(fastest)
    total = val.number("total_time_s", total_time_s, t_min, 1e8)
    return [t * total / t_min for t in fastest]


def search_rows(vehicle, track, targets, n_jobs, q, braking, settings):
    """Raw search rows (:class:`SectionPlan`) per subsection."""
    items = list(zip(track.sections, targets))
    return _run_parallel(_optimise_items, items, n_jobs, _planning_vehicle(vehicle), q, braking, settings)


def optimised_sections(vehicle, track, targets, n_jobs, q, braking, settings, soc_balance="subsection", rows=None):
    """The optimised SectionResults for the given running times, a record of the journey (the SOC
    balance over the journey, or a battery-electric's dwell energy; None otherwise) and the raw search
    rows (given ``rows`` are used instead of searching); errors name the subsection."""
    from .energy_management import balance_journey

    if rows is None:
        rows = search_rows(vehicle, track, targets, n_jobs, q, braking, settings)
    items = list(zip(track.sections, targets))
    journey = balance_journey(vehicle, items, rows, settings) if soc_balance == "journey" else None
    hybrid = _hybrid_active(vehicle)
    plans = []
    for i, ((sec, target), (_, st, p, s_cr, x, q_opt, t, f, sims)) in enumerate(zip(items, rows)):
        if st == SEARCH_INFEASIBLE:
            raise InfeasibleError(f"{_section_label(sec)}: running time {target:.2f} s cannot be met")
        if st == SEARCH_SOC_LOW:
            raise InfeasibleError(
                f"{_section_label(sec)}: the battery cannot be balanced -- even charging with x = -1 ends "
                "below the starting SOC (battery.capacity_wh, its limits or the SOC window are too small)")
        if st == SEARCH_SOC_HIGH:
            raise InfeasibleError(
                f"{_section_label(sec)}: the battery cannot be balanced -- even pure M/G drive (x = 1) ends "
                "above the starting SOC")
        if st != SEARCH_OK:
            raise SimulationError(f"{_section_label(sec)}: the search failed (status {st})")
        soc0 = None
        if journey is not None:
            x, soc0 = journey["x"], journey["soc_starts"][i]
        if not hybrid:
            x = 0.0  # Hybrid 2's search balances a battery that is not there (its x is a placeholder)
        plans.append((sec, p, s_cr, q_opt, target, sims, x, soc0))
    if isinstance(vehicle, el.BatteryElectricVehicle):
        sections, dwell_j = _battery_sections(vehicle, [plan[:6] for plan in plans])
        return sections, {"dwell_energy_j": dwell_j}, rows
    sections = [_section_result(vehicle, sec, p, s_cr, q_opt, target, simulations=sims, x=x, soc0=soc0)
                for sec, p, s_cr, q_opt, target, sims, x, soc0 in plans]
    return sections, journey, rows
