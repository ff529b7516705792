"""A global-optimum reference for one subsection: dynamic programming with a time price.

:func:`optimal_reference` minimises fuel (simple vehicle: energy) from rest to rest over one
subsection for a given running time, on a distance x speed grid, with the vehicle model of the
step kernels, the speed limits and the gradients. :func:`optimality_gaps` compares a journey of
:func:`fastrail.optimise` with it subsection by subsection; :func:`format_gaps` prints the table.

The discrete problem (compiled in ``fastrail.kernels.dp``, plain-Python twin in
``fastrail.reference_dp``):

* stages of equal length ds = L / ceil(L / ds_m); states e_k = k de, de = 2 ds da, i.e. speeds
  sqrt(k de): the grid is uniform in v^2 so that every transition's acceleration is a multiple
  of ``da_m_s2``, at any speed (a grid uniform in v resolves accelerations only to v dv / ds,
  0.2 m/s^2 at 20 m/s for dv = 0.1 m/s, ds = 10 m: far too coarse to coast);
* a transition j -> k over a stage: constant acceleration, dt = 2 ds / (v_j + v_k), wheel force
  F = m_eff a + the resistance and gradient force averaged over the stage (exact work); feasible
  when the traction limit (at the time-mean speed, or at the speed 1 s earlier as the step
  kernel's explicit Euler takes it), the comfort limit |a| <= a_max in traction and
  the braking deceleration hold, and the speed stays within the limits (exactly: v^2 is linear
  over a stage, so checking the ends and a limit change inside suffices);
* cost = fuel + lambda dt; lambda (the time price) by bisection so that the running time meets
  the target. The DP's running time is piecewise constant in lambda: the two bracketing solutions
  are both on the lower convex hull of the grid's (time, fuel) points, and the reported fuel is
  the hull interpolated at the target time; the returned profile is the faster bracket (it meets
  the target), with its own fuel in ``profile_cost``.

Relaxations against the heuristic, which make the reference a lower bound in these respects:
any gear whose engine speed lies between idle and maximum (no shift schedule, no one-shift-per-
second rule), and the operating point at the transition's time-mean speed.
"""

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from .. import validation as val
from ..errors import FastrailError, InfeasibleError
from ..kernels.codes import ACCEL, BRAKE, COAST, CRUISE
from ..kernels.dp import solve, traction_envelope, transition_fuel
from ..kernels.pack import pack_vehicle
from ..vehicles.conventional import SimpleVehicle
from ..vehicles.electric import DieselElectricVehicle
from ..vehicles.tractive_effort import TractiveEffortVehicle
from ..vehicles.hybrid import HybridVehicle

DS_RANGE_M = (1.0, 500.0)
DA_RANGE_M_S2 = (1e-4, 0.5)


@dataclass(frozen=True)
class DPGrid:
    """Grid of the dynamic programme.

    Parameters
    ----------
    ds_m : float
        Largest stage length; stages are L / ceil(L / ds_m) long [m].
    da_m_s2 : float
        Acceleration resolution: the v^2 grid step is de = 2 ds da [m/s^2].
    """

    ds_m: float = 40.0
    da_m_s2: float = 0.005

    def __post_init__(self):
        val.number("grid.ds_m", self.ds_m, *DS_RANGE_M)
        val.number("grid.da_m_s2", self.da_m_s2, *DA_RANGE_M_S2)

    def refined(self):
        """The 2x refined grid: half the stage length and half the acceleration resolution."""
        return DPGrid(self.ds_m / 2.0, self.da_m_s2 / 2.0)


DEFAULT_GRID = DPGrid()


@dataclass(frozen=True, eq=False)
class Problem:
    """The discrete problem of one subsection on one grid (stage-independent transitions)."""

    ds: float
    de: float
    meff: float
    n_stages: int
    j_in: np.ndarray  # per stage: highest start node (speed limit)
    j_out: np.ndarray  # per stage: highest end node
    theta: np.ndarray  # per stage: where a limit changes inside it (fraction; 0 none)
    e_c: np.ndarray  # per stage: highest v^2 at that change [grid steps]
    gid: np.ndarray  # per stage: row of its static force
    f_static: np.ndarray  # unique static forces [N]
    klo: np.ndarray
    khi: np.ndarray
    off: np.ndarray
    a: np.ndarray
    dt: np.ndarray
    vm: np.ndarray
    f_dyn: np.ndarray
    fuel: np.ndarray  # (n_static, n_transitions)
    gear: np.ndarray  # (n_static, n_transitions), 0-based, -1 none

    @property
    def n_nodes(self):
        return self.klo.size


def stage_static_forces(body, section, n_stages, ds):
    """Rolling resistance r0 cos(theta) + gradient force m g sin(theta) averaged over every stage [N]
    (``body`` the vehicle record's :class:`~fastrail.kernels.params.Body`)."""
    mass, r0 = body.mass_kg, body.res_const_n
    gx = np.append(section.grade_x_m, section.length_m)
    g = section.grade
    cos_g = 1.0 / np.sqrt(1.0 + g * g)
    piece_force = r0 * cos_g + mass * body.gravity_m_s2 * g * cos_g
    # work of the piecewise-constant force from 0 to x, then differences per stage
    cum = np.concatenate([[0.0], np.cumsum(piece_force * np.diff(gx))])
    x = np.arange(n_stages + 1) * ds
    x[-1] = section.length_m
    work = np.interp(x, gx, cum)
    return np.diff(work) / np.diff(x)


def stage_speed_limits(section, n_stages, ds, v_max, de):
    """Speed-limit constraints of every stage in v^2 grid steps: (j_in, j_out, theta, e_c).

    One limit on the open stage: start and end node below it. One change inside, at the fraction
    theta of the stage: the start below the first limit, the end below the second, and v^2 at the
    change, (1 - theta) e_j + theta e_k (v^2 is linear in s), below the lower of the two. More than
    one change inside a stage (pieces shorter than ds): below the lowest, on the whole stage.
    A node on a stage boundary belongs to both stages, so it keeps the limits on either side.
    """
    lx = np.append(section.limit_x_m, section.length_m)
    lv = np.minimum(section.limit_v_m_s, v_max)
    j_in = np.empty(n_stages, dtype=np.int64)
    j_out = np.empty(n_stages, dtype=np.int64)
    theta = np.zeros(n_stages)
    e_c = np.zeros(n_stages)
    for i in range(n_stages):
        a, b = i * ds, (i + 1) * ds
        inside = np.nonzero((lx[:-1] < b - 1e-9) & (lx[1:] > a + 1e-9))[0]
        v_in, v_out = lv[inside[0]], lv[inside[-1]]
        if inside.size > 2:
            v_in = v_out = lv[inside].min()
        j_in[i] = int(math.floor(v_in * v_in / de + 1e-9))
        j_out[i] = int(math.floor(v_out * v_out / de + 1e-9))
        if inside.size == 2:
            theta[i] = (lx[inside[1]] - a) / (b - a)
            e_c[i] = min(v_in, v_out) ** 2 / de
    return j_in, j_out, theta, e_c


def transition_tables(body, de, ds, jmax_all, f_static, f_top):
    """Stage-independent transitions: reach windows per node and per-transition a, dt, vm, f_dyn.

    The window of node j holds every node reachable within the vehicle's accelerations: upwards the
    comfort limit and ``f_top[j]``, the largest traction force at any speed >= v_j; downwards
    braking or the strongest coasting deceleration (in traction the train slows less than
    coasting). The kernel marks the infeasible transitions inside the window. ``body``: the vehicle
    record's :class:`~fastrail.kernels.params.Body`.
    """
    meff = body.rot_factor * body.mass_kg
    r1, r2 = body.res_linear_n_s_m, body.res_quad_n_s2_m2
    n = jmax_all + 1
    e = np.arange(n) * de
    v = np.sqrt(e)
    a_up = np.minimum(body.accel_max_m_s2, (f_top - min(0.0, float(f_static.min()))) / meff)
    a_dn = np.maximum(body.brake_decel_m_s2, (r1 * v + r2 * v * v + max(0.0, float(f_static.max()))) / meff)
    klo = np.maximum(np.ceil((e - 2.0 * ds * a_dn) / de - 1e-9), 0).astype(np.int64)
    khi = np.minimum(np.floor((e + 2.0 * ds * a_up) / de + 1e-9), n - 1).astype(np.int64)
    counts = khi - klo + 1
    off = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    jj = np.repeat(np.arange(n), counts)
    kk = klo[jj] + (np.arange(counts.sum()) - off[jj])
    vj, vk = v[jj], v[kk]
    vsum = vj + vk
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(vsum > 0.0, 2.0 * ds / vsum, np.inf)
        # exact stage averages with v^2 linear in s: mean of v^2 and of v
        v_avg = np.where(vsum > 0.0, (2.0 / 3.0) * (vj * vj + vj * vk + vk * vk) / vsum, 0.0)
    a = (e[kk] - e[jj]) / (2.0 * ds)
    f_dyn = meff * a + r1 * v_avg + r2 * 0.5 * (e[jj] + e[kk])
    return klo, khi, off, a, dt, 0.5 * vsum, f_dyn


def build_problem(vehicle, section, grid):
    """The discrete problem of ``section`` on ``grid`` with the transition fuel of every static force."""
    veh = pack_vehicle(vehicle)
    body = veh.body
    n_stages = max(1, int(math.ceil(section.length_m / grid.ds_m - 1e-9)))
    ds = section.length_m / n_stages
    de = 2.0 * ds * grid.da_m_s2
    f_stage = stage_static_forces(body, section, n_stages, ds)
    # stages of one gradient piece share a row (rounding of the work differences aside)
    f_static, gid = np.unique(np.round(f_stage, 6), return_inverse=True)
    j_in, j_out, theta, e_c = stage_speed_limits(section, n_stages, ds, body.speed_max_m_s, de)
    n_nodes = int(max(j_in.max(), j_out.max())) + 1
    f_top = np.maximum.accumulate(traction_envelope(veh, np.sqrt(np.arange(n_nodes) * de))[::-1])[::-1]
    klo, khi, off, a, dt, vm, f_dyn = transition_tables(body, de, ds, n_nodes - 1, f_static, f_top)
    fuel = np.empty((f_static.size, a.size))
    gear = np.empty((f_static.size, a.size), dtype=np.int64)
    for u, fs in enumerate(f_static):
        transition_fuel(veh, float(fs), ds, a, dt, vm, f_dyn, fuel[u], gear[u])
    return Problem(ds=ds, de=de, meff=body.rot_factor * body.mass_kg, n_stages=n_stages, j_in=j_in, j_out=j_out, theta=theta, e_c=e_c, gid=gid.astype(np.int64), f_static=f_static,
                   klo=klo, khi=khi, off=off, a=a, dt=dt, vm=vm, f_dyn=f_dyn, fuel=fuel, gear=gear)


def solve_compiled(problem, lam):
    """(cost, fuel, time, path nodes) of the compiled DP at time price ``lam``."""
    p = problem
    value = np.empty(p.n_nodes)
    policy = np.empty((p.n_stages, p.n_nodes), dtype=np.int64)
    cost, fuel, t = solve(float(lam), p.fuel, p.dt, p.klo, p.khi, p.off, p.gid, p.j_in, p.j_out, p.theta, p.e_c,
                          value, policy)
    return cost, fuel, t, _path(policy, cost)


def _path(policy, cost):
    if not math.isfinite(cost):
        return None
    nodes = np.zeros(policy.shape[0] + 1, dtype=np.int64)
    for i in range(policy.shape[0]):
        nodes[i + 1] = policy[i, nodes[i]]
    return nodes


@dataclass(frozen=True)
class _Point:
    lam: float
    fuel: float
    time_s: float
    nodes: np.ndarray = field(compare=False, repr=False)


def price_search(solve_at, target_time_s, lam_scale, time_tol_s=0.05, max_iter=60, lam_rtol=1e-4):
    """Bisection (in log lambda) on the time price so that the DP's running time meets the target.

    ``solve_at(lam)`` -> (cost, fuel, time, nodes). Returns (fast, slow): the solutions with
    time <= target and time > target closest in lambda (slow is None when even lambda = 0 arrives
    in time). Stops when the two times are within ``time_tol_s`` or lambda is resolved to ``lam_rtol``
    (the DP's time is piecewise constant in lambda: the last jump can exceed ``time_tol_s``).
    """

    def at(lam):
        _, f, t, nodes = solve_at(lam)
        return _Point(lam, f, t, nodes)

    zero = at(0.0)
    if zero.time_s <= target_time_s:
        return zero, None
    hi = at(lam_scale)
    n = 0
    while hi.time_s > target_time_s:
        lo = hi
        hi = at(hi.lam * 4.0)
        n += 1
        if n > 40:
            return None, hi  # the grid cannot run this fast
    lo = zero
    if hi.lam > lam_scale:
        lo = at(hi.lam / 4.0)
    for _ in range(max_iter):
        if lo.time_s - hi.time_s <= time_tol_s or hi.lam - lo.lam <= lam_rtol * hi.lam:
            break
        if lo.lam > 0.0:
            # the time falls roughly linearly in log lambda: interpolate, kept inside the bracket
            w = (lo.time_s - target_time_s) / (lo.time_s - hi.time_s)
            w = min(max(w, 0.1), 0.9)
            mid = at(math.exp((1.0 - w) * math.log(lo.lam) + w * math.log(hi.lam)))
        else:
            mid = at(0.5 * hi.lam)
        if mid.time_s <= target_time_s:
            hi = mid
        else:
            lo = mid
    return hi, lo


def hull_cost(fast, slow, target_time_s):
    """Fuel at the target time on the segment of the lower convex hull through both brackets."""
    if slow is None or slow.time_s <= fast.time_s:
        return fast.fuel
    w = (slow.time_s - target_time_s) / (slow.time_s - fast.time_s)
    return w * fast.fuel + (1.0 - w) * slow.fuel


@dataclass(frozen=True, eq=False)
class OptimalReference:
    """The DP optimum of one subsection at a running time (SI; simple vehicle: energy).

    Parameters
    ----------
    index : int
        Subsection (journey order).
    vehicle_name : str
        Name of the vehicle.
    target_time_s : float
        Running time asked for [s].
    time_s : float
        Running time of the returned profile (the faster bracket, <= target) [s].
    fuel_kg : float
        Fuel at the target time on the lower convex hull of the DP's solutions (0 for the simple
        vehicle) [kg].
    energy_j : float
        Fuel energy at the target time (simple vehicle: traction energy less regeneration) [J].
    profile_cost : float
        Fuel [kg] (simple vehicle: energy [J]) of the returned profile itself.
    lam : float
        Time price of the returned profile [kg/s] (simple vehicle: [W]).
    bracket : tuple
        (time_fast_s, cost_fast, lam_fast, time_slow_s, cost_slow, lam_slow): the two DP solutions
        around the target (slow entries nan when even lambda = 0 arrives in time).
    position_m : numpy.ndarray
        Stage boundaries [m].
    speed_m_s : numpy.ndarray
        Optimal speed at the stage boundaries [m/s].
    force_n : numpy.ndarray
        Wheel force per stage, > 0 traction, < 0 braking [N].
    gear : numpy.ndarray
        Gear per stage, 1-based (0: none / simple vehicle) [-].
    regime : numpy.ndarray
        Per stage (``fastrail.kernels.codes``): accelerate, cruise (traction, not faster), coast
        (|F| <= m_eff da, the grid's force resolution), brake [-].
    dt_s : numpy.ndarray
        Duration of every stage [s].
    grid : DPGrid
        The grid asked for.
    ds_m : float
        Stage length used [m].
    de_m2_s2 : float
        Step of the v^2 grid [m^2/s^2].
    n_nodes : int
        Speed nodes.
    n_transitions : int
        Transitions per stage.
    solve_s : float
        Wall time of the solve at this grid [s].
    refined_cost : float
        The same quantity as ``cost`` on ``grid.refined()`` (nan without the check).
    refinement_change : float
        (refined_cost - cost) / |cost| (nan without the check) [-].
    """

    index: int
    vehicle_name: str
    target_time_s: float
    time_s: float
    fuel_kg: float
    energy_j: float
    profile_cost: float
    lam: float
    bracket: tuple
    position_m: np.ndarray
    speed_m_s: np.ndarray
    force_n: np.ndarray
    gear: np.ndarray
    regime: np.ndarray
    dt_s: np.ndarray
    grid: DPGrid
    ds_m: float
    de_m2_s2: float
    n_nodes: int
    n_transitions: int
    solve_s: float
    refined_cost: float = float("nan")
    refinement_change: float = float("nan")

    @property
    def cost(self):
        """fuel_kg for a fuelled vehicle, energy_j for the simple vehicle."""
        return self.energy_j if self.fuel_kg == 0.0 and self.energy_j != 0.0 else self.fuel_kg


def _diesel_view(vehicle):
    if isinstance(vehicle, HybridVehicle):
        return vehicle.as_diesel()  # purely diesel-driven, with the hybrid's mass
    return vehicle


def _lam_scale(vehicle, problem):
    """A time price of the order of the vehicle's fuel per second at full power."""
    veh = pack_vehicle(vehicle)
    if isinstance(vehicle, SimpleVehicle):
        return float(veh.drive.power_max_w)
    if isinstance(vehicle, TractiveEffortVehicle):  # the largest wheel power of its effort curve
        v = np.linspace(0.0, vehicle.speed_max_m_s, 301)
        p_max = float(np.max(traction_envelope(veh, v) * v))
        # a diesel's cost is fuel: its fuel rate at that power
        return p_max if vehicle.cost_is_energy else float(vehicle.engine.fuel_rate_kg_s(p_max))
    if vehicle.cost_is_energy:  # electric and battery-electric: energy [J], their power at full traction
        return float(veh.drive.power_max_w)
    if isinstance(vehicle, DieselElectricVehicle):  # its generator set's fuel rate at full wheel power
        drv, tab = veh.drive, veh.genset_fuel_kg_s
        p_sup = drv.power_max_w / drv.efficiency + drv.aux_power_w
        return float(np.interp(p_sup, np.arange(tab.size) / drv.genset_inv_step_1_w, tab))
    return float(veh.body.n_units * veh.engine.fuel_k_kg_j * 300e3)


def profile_of(problem, nodes):
    """Speeds, forces, gears, regimes and durations along a path of nodes."""
    p = problem
    tr = np.array([p.off[j] + k - p.klo[j] for j, k in zip(nodes[:-1], nodes[1:])], dtype=np.int64)
    force = p.f_dyn[tr] + p.f_static[p.gid]
    gear = np.maximum(p.gear[p.gid, tr] + 1, 0)
    a = p.a[tr]
    f_tol = p.meff * p.de / (2.0 * p.ds)  # one step of the grid's acceleration resolution, as a force
    regime = np.where(force > f_tol, np.where(a > 0.0, ACCEL, CRUISE), np.where(force < -f_tol, BRAKE, COAST))
    return np.sqrt(nodes * p.de), force, gear, regime.astype(np.int64), p.dt[tr]


def _grid(grid):
    if grid is None:
        return DEFAULT_GRID
    if not isinstance(grid, DPGrid):
        raise FastrailError(f"grid must be a fastrail.DPGrid or None, got {type(grid).__name__}")
    return grid


def minimum_running_time_s(vehicle, track, index):
    """The time-optimal running time of subsection ``index`` (:func:`fastrail.time_optimal`) [s]."""
    from ..solve.sections import fastest_rows

    return fastest_rows(vehicle, track)[index][0]


def solve_section(vehicle, section, target_time_s, grid, time_tol_s=0.05):
    """The DP reference of one section on one grid (no refinement check): (problem, fast, slow, seconds).

    ``tests/test_dp.py`` holds ``kernels.dp`` equal to the plain-Python twin in ``fastrail.testing.twin_dp``.
    """
    t0 = _time.perf_counter()
    problem = build_problem(vehicle, section, grid)
    solve_at = lambda lam: solve_compiled(problem, lam)  # noqa: E731
    fast, slow = price_search(solve_at, target_time_s, _lam_scale(vehicle, problem), time_tol_s)
    return problem, fast, slow, _time.perf_counter() - t0


def optimal_reference(vehicle, track, index, target_time_s, grid=None, refine=True, time_tol_s=0.05):
    """Fuel-optimal (simple vehicle: energy-optimal) run of subsection ``index`` in ``target_time_s``,
    by dynamic programming on a distance x speed grid (see the module docstring for the model).

    A hybrid runs purely diesel-driven (:meth:`HybridVehicle.as_diesel`). The gear is the cheapest
    feasible one at each transition -- a relaxation of the heuristic's shift schedule, so in that
    respect the reference is a lower bound. The fuel reported is the DP's lower convex hull at the
    target time (between the two bracketing time prices); the profile is the faster bracket.

    Parameters
    ----------
    vehicle : HydroMechanicVehicle, HybridVehicle, SimpleVehicle or str
        The vehicle, or a built-in name / TOML path.
    track : Track or str
        The line, or a built-in name / TOML path.
    index : int
        0-based subsection in journey order.
    target_time_s : float
        Running time [s], at least the time-optimal running time of :func:`fastrail.time_optimal`.
    grid : DPGrid, optional
        Stage length and acceleration resolution (default ``DPGrid()``: 40 m, 0.005 m/s^2).
    refine : bool
        Also solve on ``grid.refined()`` and report the relative change (the refinement check).
    time_tol_s : float
        The price bisection stops when its two bracketing running times are this close [s].

    Returns
    -------
    OptimalReference
    """
    from ..solve.inputs import section_label, as_track, as_vehicle, check_climbable

    vehicle, track = as_vehicle(vehicle), as_track(track)
    index = val.integer("index", index, 0, len(track.sections) - 1)
    grid = _grid(grid)
    if not isinstance(refine, bool):
        raise FastrailError(f"refine must be True or False, got {refine!r}")
    time_tol_s = val.number("time_tol_s", time_tol_s, 1e-6, 10.0)
    section = track.sections[index]
    model = _diesel_view(vehicle)
    check_climbable(model, section)
    t_min = minimum_running_time_s(model, track, index)
    target = val.number("target_time_s", target_time_s, 0.0, 1e7, lo_open=True)
    if target < t_min:
        raise InfeasibleError(f"{section_label(section)}: target_time_s = {target:g} s is below the minimum "
                              f"running time {t_min:.2f} s (fastrail.time_optimal); allowed: >= {t_min:.2f} s")
    problem, fast, slow, seconds = solve_section(model, section, target, grid, time_tol_s=time_tol_s)
    if fast is None:
        raise InfeasibleError(
            f"{section_label(section)}: on the grid ds_m = {grid.ds_m:g}, da_m_s2 = {grid.da_m_s2:g} the DP "
            f"cannot run in {target:g} s (its fastest takes {slow.time_s:.2f} s); refine the grid")
    cost = hull_cost(fast, slow, target)
    refined_cost = change = float("nan")
    if refine:
        _, f2, s2, _ = solve_section(model, section, target, grid.refined(), time_tol_s=time_tol_s)
        if f2 is not None:
            refined_cost = hull_cost(f2, s2, target)
            change = (refined_cost - cost) / abs(cost) if cost != 0.0 else float("nan")
    speed, force, gear, regime, dt = profile_of(problem, fast.nodes)
    simple = model.cost_is_energy  # energy [J]: every electric kind, the simple and tractive-effort vehicles
    nan = float("nan")
    bracket = (fast.time_s, fast.fuel, fast.lam) + ((slow.time_s, slow.fuel, slow.lam) if slow else (nan, nan, nan))
    return OptimalReference(
        index=index, vehicle_name=vehicle.name, target_time_s=target, time_s=float(fast.time_s),
        fuel_kg=0.0 if simple else float(cost),
        energy_j=float(cost) if simple else float(cost) * model.engine.fuel_lhv_j_kg,
        profile_cost=float(fast.fuel), lam=float(fast.lam), bracket=bracket,
        position_m=np.linspace(0.0, section.length_m, problem.n_stages + 1), speed_m_s=speed, force_n=force,
        gear=gear, regime=regime, dt_s=dt, grid=grid, ds_m=problem.ds, de_m2_s2=problem.de,
        n_nodes=problem.n_nodes, n_transitions=int(problem.a.size), solve_s=seconds,
        refined_cost=float(refined_cost), refinement_change=float(change),
    )


@dataclass(frozen=True)
class GapRow:
    """One subsection of :func:`optimality_gaps` (fuel in kg; simple vehicle: energy in J).

    Parameters
    ----------
    index : int
        Subsection (journey order).
    time_s : float
        The heuristic's running time, the reference's target [s].
    heuristic : float
        The heuristic's fuel [kg] (simple vehicle: energy [J]).
    reference : float
        The DP reference at the same running time [kg] (simple vehicle: [J]).
    gap : float
        (heuristic - reference) / reference [-].
    refinement_change : float
        Relative change of the reference on the 2x refined grid (nan without the check) [-].
    solve_s : float
        Wall time of the reference at the grid [s].
    """

    index: int
    time_s: float
    heuristic: float
    reference: float
    gap: float
    refinement_change: float
    solve_s: float


@dataclass(frozen=True)
class GapReport:
    """Per-subsection optimality gaps of a journey and the journey total.

    Parameters
    ----------
    rows : tuple of GapRow
        One per subsection compared.
    unit : str
        "kg" (fuel) or "J" (simple vehicle: energy).
    grid : DPGrid
        The grid of the reference.
    """

    rows: tuple
    unit: str
    grid: DPGrid

    @property
    def heuristic_total(self):
        return sum(r.heuristic for r in self.rows)

    @property
    def reference_total(self):
        return sum(r.reference for r in self.rows)

    @property
    def gap_total(self):
        return (self.heuristic_total - self.reference_total) / abs(self.reference_total)


def _gap_chunk(items, vehicle, track, grid, refine):
    out = []
    for index, time_s, heuristic in items:
        ref = optimal_reference(vehicle, track, index, time_s, grid=grid, refine=refine)
        out.append((index, time_s, heuristic, ref.cost, ref.refinement_change, ref.solve_s))
    return out


def optimality_gaps(vehicle, track, journey, n_jobs=2, grid=None, refine=True, indices=None):
    """The regime heuristic's optimality gap per subsection of ``journey`` against the DP reference.

    For every subsection the reference runs in the heuristic's own running time; gap =
    (heuristic - reference) / reference. Subsections run in parallel on threads.

    Parameters
    ----------
    vehicle : HydroMechanicVehicle, HybridVehicle, SimpleVehicle or str
        The vehicle the journey was optimised for.
    track : Track or str
        Its line.
    journey : JourneyResult
        From :func:`fastrail.optimise` (``time_s`` and ``fuel_kg`` / ``energy_j`` per subsection).
    n_jobs : int
        Parallel threads (-1: one per subsection).
    grid : DPGrid, optional
        Grid of the reference (default ``DPGrid()``).
    refine : bool
        Also run the refinement check (2x refined grid, about 16 times the cost).
    indices : sequence of int, optional
        Only these subsections (default: all of the journey).

    Returns
    -------
    GapReport
    """
    from ..solve.inputs import check_n_jobs, as_track, as_vehicle
    from ..solve.sections import run_parallel

    vehicle, track = as_vehicle(vehicle), as_track(track)
    grid = _grid(grid)
    n_jobs = check_n_jobs(n_jobs)
    simple = vehicle.cost_is_energy
    by_index = {s.index: s for s in journey.sections}
    wanted = sorted(by_index) if indices is None else [val.integer("indices[]", i, 0, len(track.sections) - 1)
                                                       for i in indices]
    for i in wanted:
        if i not in by_index:
            raise FastrailError(f"indices: subsection {i} is not in the journey (it has {sorted(by_index)})")
    items = [(i, by_index[i].time_s, by_index[i].energy_j if simple else by_index[i].fuel_kg) for i in wanted]
    rows = run_parallel(_gap_chunk, items, n_jobs, vehicle, track, grid, refine)
    gap_rows = tuple(GapRow(index=i, time_s=t, heuristic=h, reference=r, gap=(h - r) / abs(r), refinement_change=c,
                            solve_s=s) for i, t, h, r, c, s in rows)
    return GapReport(rows=gap_rows, unit="J" if simple else "kg", grid=grid)


def format_gaps(report):
    """The gap table as text (one line per subsection, then the total).

    Parameters
    ----------
    report : GapReport
        From :func:`optimality_gaps`.

    Returns
    -------
    str
    """
    scale, unit = (1e-6, "MJ") if report.unit == "J" else (1.0, "kg")
    g = report.grid
    lines = [f"Optimality gap of the regime heuristic against the DP reference (grid ds = {g.ds_m:g} m, "
             f"da = {g.da_m_s2:g} m/s^2; same running time per subsection)",
             f"{'sub':>4} {'time s':>8} {'heur ' + unit:>10} {'ref ' + unit:>10} {'gap %':>7} {'refine %':>9} "
             f"{'solve s':>8}"]
    for r in report.rows:
        ch = "n/a" if math.isnan(r.refinement_change) else f"{100 * r.refinement_change:+.2f}"
        lines.append(f"{r.index:>4} {r.time_s:>8.1f} {r.heuristic * scale:>10.4f} {r.reference * scale:>10.4f} "
                     f"{100 * r.gap:>7.2f} {ch:>9} {r.solve_s:>8.2f}")
    lines.append(f"{'all':>4} {sum(r.time_s for r in report.rows):>8.1f} {report.heuristic_total * scale:>10.4f} "
                 f"{report.reference_total * scale:>10.4f} {100 * report.gap_total:>7.2f}")
    lines.append("gap = (heuristic - reference) / reference; refine = change of the reference on the 2x refined "
                 "grid (half ds, half da); the reference relaxes the shift schedule (any feasible gear)")
    return "\n".join(lines)
