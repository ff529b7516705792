"""Plain-Python twin of ``fastrail.kernels.dp``: the DP reference written for clarity (slow).

Same discrete problem as :mod:`fastrail.studies.optimal_reference`, stated per stage and per pair of
speed nodes without the kernel's flat arrays, shared rows or reach windows: every pair (j, k) is
tried, so the twin also checks that the kernel's windows drop no feasible transition. The model
tables (full-load torque less auxiliaries, converter tables) and the engine and transmission
records come from ``pack_vehicle`` (read by name, ``kernels.params``), like ``fastrail.testing.twin``;
every other number is derived here from the vehicle fields.
``tests/test_dp.py`` holds kernel and twin equal on small grids. Use only with small grids.
"""

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..kernels.pack import pack_vehicle
from ..vehicles.components import GRAVITY_M_S2
from .twin import UniformTable2
from ..vehicles.conventional import SimpleVehicle
from ..vehicles.electric import DieselElectricVehicle
from ..vehicles.tractive_effort import DieselTractiveEffortVehicle, TractiveEffortVehicle

KERNEL_STEP_S = 1.0  # the step kernel's traction limit lags the speed by up to one step
# vehicles of the simple kind: Davis resistance, a traction limit, constant efficiency, regeneration;
# their cost is energy, but the generator-set vehicles' (GENSET_VEHICLES) fuel from their packed table
ENERGY_VEHICLES = (SimpleVehicle, TractiveEffortVehicle, DieselElectricVehicle)
GENSET_VEHICLES = (DieselTractiveEffortVehicle, DieselElectricVehicle)


def lookup(x, inv_dx, tab):
    """Linear interpolation on the uniform grid 0, dx, 2 dx, ... (clamped at both ends)."""
    return float(np.interp(x * inv_dx, np.arange(tab.size), tab))


@dataclass
class ReferenceProblem:
    vehicle: object
    length_m: float
    ds: float
    de: float
    n_stages: int
    n_nodes: int
    static_force_n: list  # per stage: rolling resistance + gradient, averaged
    allowed: list  # per stage: function (j, k) -> within the speed limits


def _static_forces(vehicle, section, n_stages, ds):
    mass = vehicle.mass_kg
    if isinstance(vehicle, ENERGY_VEHICLES):
        r0 = vehicle.davis_a_n
    else:
        r0 = vehicle.rolling_coefficient * mass * GRAVITY_M_S2
    out = []
    ends = list(section.grade_x_m[1:]) + [section.length_m]
    for i in range(n_stages):
        a, b = i * ds, (i + 1) * ds if i < n_stages - 1 else section.length_m
        work = 0.0
        for x0, x1, g in zip(section.grade_x_m, ends, section.grade):
            overlap = max(0.0, min(b, x1) - max(a, x0))
            cos_g = 1.0 / math.sqrt(1.0 + g * g)
            work += (r0 * cos_g + mass * GRAVITY_M_S2 * g * cos_g) * overlap
        out.append(round(work / (b - a), 6))
    return out


def _limit_check(section, i, ds, v_max, de):
    """(j, k) -> True when v^2, linear over the stage, stays within every limit piece it crosses."""
    a, b = i * ds, (i + 1) * ds
    starts = list(section.limit_x_m)
    ends = starts[1:] + [section.length_m]
    pieces = [(max(x0, a), min(x1, b), min(v, v_max)) for x0, x1, v in zip(starts, ends, section.limit_v_m_s)
              if x0 < b - 1e-9 and x1 > a + 1e-9]
    if len(pieces) > 2:  # pieces shorter than a stage: the lowest limit on the whole stage
        v_low = min(p[2] for p in pieces)
        pieces = [(a, b, v_low)]

    def ok(j, k):
        for x0, x1, v in pieces:
            for x in (x0, x1):
                theta = (x - a) / (b - a)
                e = (1.0 - theta) * j + theta * k  # v^2 at x, in grid steps
                # the kernel bounds node indices (floor of v^2 / de): compare the same way
                if theta in (0.0, 1.0):
                    if (j if theta == 0.0 else k) > math.floor(v * v / de + 1e-9):
                        return False
                elif e > v * v / de + 1e-9 * max(1.0, abs(e)):
                    return False
        return True

    return ok


def build_problem_reference(vehicle, section, grid):
    """The discrete problem of ``section`` on ``grid`` (see :mod:`fastrail.studies.optimal_reference`)."""
    n_stages = max(1, int(math.ceil(section.length_m / grid.ds_m - 1e-9)))
    ds = section.length_m / n_stages
    de = 2.0 * ds * grid.da_m_s2
    v_max = min(vehicle.speed_max_m_s, section.max_limit_m_s)
    n_nodes = int(math.floor(v_max * v_max / de + 1e-9)) + 1
    allowed = [_limit_check(section, i, ds, vehicle.speed_max_m_s, de) for i in range(n_stages)]
    return ReferenceProblem(vehicle, section.length_m, ds, de, n_stages, n_nodes,
                            _static_forces(vehicle, section, n_stages, ds), allowed)


def resistance_speed_part(vehicle, v_avg, e_avg):
    """Speed-dependent running resistance averaged over a stage: B <v> + C <v^2> [N]."""
    if isinstance(vehicle, ENERGY_VEHICLES):
        return vehicle.davis_b_n_s_m * v_avg + vehicle.davis_c_n_s2_m2 * e_avg
    c = 0.5 * vehicle.air_density_kg_m3 * vehicle.drag_coefficient * vehicle.frontal_area_m2
    return c * e_avg


class DieselModel:
    """Wheel force -> gear -> converter / locked -> engine operating point -> fuel rate."""

    def __init__(self, vehicle):
        self.veh = vehicle
        packed = pack_vehicle(vehicle)
        self.eng, self.tr = packed.engine, packed.transmission  # the kernel's scalars, read by name
        self.adhesion_force_n = packed.body.adhesion_force_max_n
        self.av_t, self.ct_t = packed.available_torque_nm, packed.converter_turbine_torque_nm
        self.c_tr, self.c_trl = packed.converter_torque_ratio, packed.converter_tr_capacity
        g = vehicle.gearbox
        self.turbine_per_speed = [vehicle.axle_ratio * r / vehicle.wheel_radius_m for r in g.ratios]
        self.force_per_torque = [r * eta * vehicle.axle_ratio * vehicle.axle_efficiency / vehicle.wheel_radius_m
                                 for r, eta in zip(g.ratios, g.efficiencies)]
        eng = self.eng
        self.w_idle, self.w_max = eng.idle_speed_rad_s, eng.max_speed_rad_s
        self.w_lock = self.tr.lockup_turbine_speed_rad_s

    def engine_fuel_rate(self, w_e, t_pump):
        eng = self.eng
        # eq. (1), the gearbox input through clutch C
        p_engine = (t_pump / self.tr.clutch_efficiency * w_e + eng.aux_power_w) / (1.0 - eng.aux_cooling_share)
        friction = (eng.friction_nm + eng.friction_nm_s_rad * w_e) * w_e
        return self.veh.n_units * eng.fuel_k_kg_j * (p_engine + friction)

    def idle_rate(self):
        return self.engine_fuel_rate(self.w_idle, 0.0)

    def gear_options(self, f, v):
        """(rate, gear) of every gear able to give wheel force f at speed v."""
        eng, tr, n = self.eng, self.tr, self.veh.n_units
        out = []
        for g, (kw, kf) in enumerate(zip(self.turbine_per_speed, self.force_per_torque)):
            w_t = kw * v
            converter = g == 0 and w_t < self.w_lock
            if converter:
                t_in = lookup(w_t, tr.converter_torque_inv_step_s_rad, self.ct_t)
            elif self.w_idle <= w_t <= self.w_max:
                t_in = min(max(lookup(w_t, eng.full_load_inv_step_s_rad, self.av_t), 0.0), tr.input_torque_max_nm)
            else:
                continue
            if f > min(self.adhesion_force_n, n * t_in * kf) * (1.0 + 1e-12):
                continue
            t_turbine = f / (n * kf)
            if converter:
                cy_inv = tr.converter_y_inv_step
                y = w_t / math.sqrt(t_turbine)
                if y >= (self.c_tr.size - 1) / cy_inv:
                    w_e, t_pump = w_t / tr.converter_speed_ratio_max, t_turbine / self.c_tr[-1]
                else:
                    w_e = math.sqrt(t_turbine / lookup(y, cy_inv, self.c_trl))
                    t_pump = t_turbine / lookup(y, cy_inv, self.c_tr)
            else:
                w_e, t_pump = w_t, t_turbine
            out.append((self.engine_fuel_rate(max(w_e, self.w_idle), t_pump), g))
        return out


def transition_cost_reference(problem, i, j, k, diesel):
    """(fuel or energy, dt) of the transition j -> k over stage i, or None if infeasible."""
    p, veh = problem, problem.vehicle
    vj, vk = math.sqrt(j * p.de), math.sqrt(k * p.de)
    if vj + vk == 0.0 or not p.allowed[i](j, k):
        return None
    dt = 2.0 * p.ds / (vj + vk)
    a = (k - j) * p.de / (2.0 * p.ds)
    v_avg = (2.0 / 3.0) * (vj * vj + vj * vk + vk * vk) / (vj + vk)
    m_eff = veh.rot_factor * veh.mass_kg
    force = m_eff * a + resistance_speed_part(veh, v_avg, 0.5 * (j + k) * p.de) + p.static_force_n[i]
    v_mean = 0.5 * (vj + vk)
    v_slow = max(min(vj, vk), v_mean - abs(a) * KERNEL_STEP_S)
    simple = isinstance(veh, ENERGY_VEHICLES)
    if force > 0.0:
        a_max = math.inf if isinstance(veh, SimpleVehicle) else veh.accel_max_m_s2
        if abs(a) > a_max:
            return None
        if simple:
            if isinstance(veh, TractiveEffortVehicle):
                cap = veh.force_max_n(v_slow)  # the effort curve (numpy.interp)
            else:
                p_cap = _wheel_power_max_w(veh)
                cap = min(veh.force_max_n, p_cap / v_slow) if v_slow > 0.0 else veh.force_max_n
            if force > cap * (1.0 + 1e-12):
                return None
            eff = veh.efficiency
            if isinstance(veh, TractiveEffortVehicle) and veh.efficiency_map is not None:  # its packed map
                eff = UniformTable2.from_packed(pack_vehicle(veh))(v_mean, force)
            if isinstance(veh, GENSET_VEHICLES):  # its fuel table at wheel power / eff + aux
                return _engine_fuel_kg_s(veh, force * v_mean / eff + veh.aux_power_w) * dt, dt
            return force * p.ds / eff, dt
        options = diesel.gear_options(force, v_mean) or diesel.gear_options(force, v_slow)
        return (min(options)[0] * dt, dt) if options else None
    if a < -veh.brake_decel_m_s2:
        return None
    if isinstance(veh, GENSET_VEHICLES):  # the engine drives the auxiliaries alone
        return _engine_fuel_kg_s(veh, veh.aux_power_w) * dt, dt
    return (veh.regen_fraction * force * p.ds if simple else diesel.idle_rate() * dt), dt


@functools.lru_cache(maxsize=16)
def _wheel_power_max_w(veh):
    """The wheel power cap [W]; the diesel-electric's: its motors' or what its generator set gives
    (cached: the vehicle property scans the full-load curve)."""
    return veh.wheel_power_max_w if isinstance(veh, DieselElectricVehicle) else veh.power_max_w


def _engine_fuel_kg_s(veh, power_w):
    """The packed fuel table of a diesel tractive-effort vehicle at engine power ``power_w`` (of a
    diesel-electric: at the generator set's electrical power) [kg/s]."""
    packed = pack_vehicle(veh)
    return lookup(power_w, packed.drive.genset_inv_step_1_w, packed.genset_fuel_kg_s)


def solve_reference(problem, lam):
    """Backward DP at time price ``lam``: (cost, fuel, time, nodes) from rest to rest."""
    p = problem
    diesel = None if isinstance(p.vehicle, ENERGY_VEHICLES) else DieselModel(p.vehicle)
    cost_to_go = [math.inf] * p.n_nodes
    cost_to_go[0] = 0.0
    choice = []
    for i in reversed(range(p.n_stages)):
        here = [math.inf] * p.n_nodes
        best_next = [-1] * p.n_nodes
        for j in range(p.n_nodes if i > 0 else 1):
            for k in range(p.n_nodes):
                step = transition_cost_reference(p, i, j, k, diesel)
                if step is None:
                    continue
                c = step[0] + lam * step[1] + cost_to_go[k]
                if c < here[j]:
                    here[j], best_next[j] = c, k
        cost_to_go = here
        choice.insert(0, best_next)
    if not math.isfinite(cost_to_go[0]):
        return math.inf, math.inf, math.inf, None
    nodes, fuel, time_s = [0], 0.0, 0.0
    for i in range(p.n_stages):
        k = choice[i][nodes[-1]]
        f, dt = transition_cost_reference(p, i, nodes[-1], k, diesel)
        fuel, time_s = fuel + f, time_s + dt
        nodes.append(k)
    return cost_to_go[0], fuel, time_s, np.array(nodes)
