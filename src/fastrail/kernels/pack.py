"""Turn vehicles and sections into the records and arrays the kernels take.

A vehicle becomes the record of its kernel family (``kernels.params``: ``SimpleParams``,
``DieselParams`` or ``HybridParams``), its parameters named and in SI units, built from the one
declaration in ``kernels.params``. Its tables are on uniform grids starting at 0 (step 1 / the
record's ``..._inv_step`` scalar): full-load torque over engine speed [N m] and the same less the
auxiliaries of eq. (1), (1 - p_m) T_full - P_aux,c / w [N m], the converter's maximum turbine torque
over turbine speed [N m], and the converter's torque ratio and torque ratio x capacity over
y = w_turbine / sqrt(T_turbine); a diesel-electric vehicle's generator-set fuel rate [kg/s] and
engine speed [rad/s] over electrical power; a battery's open-circuit voltage over SOC. Table values
are the exact model at the grid nodes. The section tuple is the limit, gradient and braking-target
arrays of a :class:`fastrail.track.Section` (the last target is the station, at the arrival speed),
and a 1-element array holding the departure speed. :func:`pack_limits` makes the searches' settings
record.
"""

import functools
import math

import numpy as np
from scipy.optimize import brentq

from .codes import SRC_BATTERY, SRC_GENSET
from ..errors import FastrailError
from ..memo import by_identity
from .params import (
    DIESEL,
    HYBRID,
    SIMPLE,
    Battery,
    Body,
    Drive,
    Engine,
    MotorGenerator,
    SearchLimits,
    Transmission,
    make,
    make_vehicle,
)
from .section_records import PaperSection
from ..vehicles.hybrid import STRATEGY_CODES, HybridVehicle
from ..vehicles.components import GRAVITY_M_S2, RPM
from ..vehicles.conventional import HydroMechanicVehicle, SimpleVehicle

TQ_STEP_RPM = 5.0  # full-load table step: breakpoints on multiples of 5 rpm are kept exactly
CT_GRID = 321  # nodes of the converter max-torque table between rest and lock-up (interpolation < 1e-4)
CY_GRID = 801  # nodes of the converter inversion tables
_NU_FINE = 8001


def _f64(x):
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64))


@by_identity()
@functools.lru_cache(maxsize=256)
def pack_vehicle(vehicle):
    """The kernel record of ``vehicle``; its class is the kernel family (``kernels.families``).
    Cached: vehicles are frozen, so by identity first (a vehicle's hash walks its whole tree, ~2 us),
    then by value (an equal vehicle built again shares the record)."""
    if isinstance(vehicle, SimpleVehicle):
        return _pack_simple(vehicle)
    if isinstance(vehicle, HydroMechanicVehicle):
        return _pack_hydro(vehicle)
    if isinstance(vehicle, HybridVehicle):
        return _pack_hybrid(vehicle)
    from ..vehicles.electric import BatteryElectricVehicle, DieselElectricVehicle, ElectricVehicle

    if isinstance(vehicle, ElectricVehicle):
        return _pack_electric(vehicle)
    if isinstance(vehicle, BatteryElectricVehicle):
        return _pack_battery_electric(vehicle)
    if isinstance(vehicle, DieselElectricVehicle):
        return _pack_diesel_electric(vehicle)
    from ..vehicles.tractive_effort import TractiveEffortVehicle

    if isinstance(vehicle, TractiveEffortVehicle):
        return _pack_tractive_effort(vehicle)
    raise FastrailError(f"vehicle must be a fastrail vehicle, got {type(vehicle).__name__}")


def pack_limits(settings, max_steps, p_ceil=1.0, x_tol=1e-9):
    """The searches' :class:`~fastrail.kernels.params.SearchLimits` from a
    :class:`fastrail.SearchSettings` and a subsection's step cap (:func:`max_steps_for`)."""
    s = settings
    return SearchLimits(max_steps=int(max_steps), p_floor=float(s.p_floor), p_ceil=float(p_ceil),
                        p_tol=float(s.p_tol), q_tol=float(s.q_tol), t_tol=float(s.time_tol_s),
                        s_cr_tol_m=float(s.s_cr_tol_m), x_tol=float(x_tol), soc_tol=float(s.soc_tol),
                        max_iter=int(s.max_iter))


def _body(veh, **values):
    return make(Body, mass_kg=veh.mass_kg, rot_factor=veh.rot_factor, speed_max_m_s=veh.speed_max_m_s,
                gravity_m_s2=GRAVITY_M_S2, **values)


def _pack_simple(veh):
    return make_vehicle(SIMPLE, **_simple_body(veh, veh.power_max_w, veh.regen_fraction, veh.brake_decel_m_s2))


def _simple_body(veh, power_max_w, regen, brake_decel, **drive):
    """The body and drive records of the simple kind (Davis resistance, caps, efficiency, regeneration);
    ``drive`` adds or overrides drive parameters."""
    body = _body(veh, brake_decel_m_s2=brake_decel, n_units=1.0, adhesion_force_max_n=veh.force_max_n,
                 accel_max_m_s2=1e9,  # no comfort limit: the force cap decides
                 res_const_n=veh.davis_a_n, res_linear_n_s_m=veh.davis_b_n_s_m, res_quad_n_s2_m2=veh.davis_c_n_s2_m2)
    values = dict(force_max_n=veh.force_max_n, power_max_w=power_max_w, efficiency=veh.efficiency,
                  regen_share=regen, aux_power_w=getattr(veh, "aux_power_w", 0.0))
    values.update(drive)
    return {"body": body, "drive": make(Drive, **values)}


def _electric_drive(veh):
    """The electric vehicle's drive parameters beyond the simple vehicle's: electric-brake caps."""
    return dict(regen_force_max_n=math.inf if veh.regen_force_max_n is None else veh.regen_force_max_n,
                regen_power_max_w=math.inf if veh.regen_power_max_w is None else veh.regen_power_max_w)


def _pack_electric(veh):
    return make_vehicle(SIMPLE, **_simple_body(veh, veh.power_max_w, veh.regen_efficiency,
                                               veh.planner_brake_decel_m_s2, **_electric_drive(veh)))


def _pack_battery_electric(veh):
    """The electric vehicle the planner optimises (``as_electric``) on the battery."""
    ev = veh.as_electric()
    fields = _simple_body(ev, ev.power_max_w, ev.regen_efficiency, ev.planner_brake_decel_m_s2,
                          supply=SRC_BATTERY, **_electric_drive(ev))
    return make_vehicle(SIMPLE, **fields, **_battery(veh.battery))


def _battery(bat):
    """The battery record and its open-circuit voltage table (the kernels' battery model is one, for
    the hybrid and the battery-electric vehicle)."""
    battery = make(Battery, capacity_as=bat.capacity_as, resistance_ohm=bat.resistance_ohm, soc_min=bat.soc_min,
                   soc_max=bat.soc_max, power_charge_max_w=bat.power_charge_max_w,
                   power_discharge_max_w=bat.power_discharge_max_w,
                   current_charge_max_a=bat.current_charge_max_a,
                   current_discharge_max_a=bat.current_discharge_max_a, ocv_inv_step=OCV_GRID - 1.0)
    ocv = _f64(np.interp(np.linspace(0.0, 1.0, OCV_GRID), bat.ocv_soc, bat.ocv_v))
    return {"battery": battery, "ocv_v": ocv}


GENSET_GRID = 801  # nodes of the generator set's fuel table over electrical power
GENSET_SPAN = 1.25  # the table reaches 125 % of the set's power (a 1 s step's mean power may pass the cap)
_W_FINE = 4001  # engine speeds scanned for the lowest one that gives a power


def genset_tables(engine, n_engines, generator_efficiency):
    """(fuel rate [kg/s] of the whole set, engine speed [rad/s]) over electrical power on a uniform grid
    from 0 to GENSET_SPAN x the set's largest power, and the grid's 1 / step [1/W].

    Per engine: shaft power P_el / (n eta_gen), engine power P_e = (P_shaft + P_aux,c) / (1 - p_m)
    (eq. 1), fuel = k_f (P_e + P_fric(w)); friction rises with speed, so the least fuel is at the
    lowest speed whose full-load power reaches P_e (found by scan and bisection). Beyond the full-load
    curve (only within one step's overshoot of the power cap) the Willans line is extended at the
    speed of the largest power.
    """
    from ..vehicles.electric import genset_max_power_w

    e = engine
    fuel_k = 1.0 / (e.indicated_efficiency * e.fuel_lhv_j_kg)
    fric0 = e.fmep_const_pa * e.displacement_m3 / (4.0 * math.pi)
    fric1 = e.fmep_per_krpm_pa / (1000.0 * RPM) * e.displacement_m3 / (4.0 * math.pi)
    w_lo, w_hi = e.idle_speed_rpm * RPM, e.max_speed_rpm * RPM
    w_scan = np.linspace(w_lo, w_hi, _W_FINE)

    def p_full(w):
        return float(e.full_load_torque_at(w / RPM)) * w

    full = np.array([p_full(w) for w in w_scan])
    w_best = float(w_scan[int(np.argmax(full))])
    p_max = genset_max_power_w(e, n_engines, generator_efficiency)
    grid = np.linspace(0.0, GENSET_SPAN * p_max, GENSET_GRID)
    fuel = np.empty(GENSET_GRID)
    speed = np.empty(GENSET_GRID)
    for k, p_el in enumerate(grid):
        p_e = (p_el / (n_engines * generator_efficiency) + e.aux_const_w) / (1.0 - e.aux_cooling_share)
        ok = np.nonzero(full >= p_e)[0]
        if ok.size == 0:
            w = w_best
        elif ok[0] == 0:
            w = w_lo
        else:
            w = brentq(lambda x: p_full(x) - p_e, w_scan[ok[0] - 1], w_scan[ok[0]], xtol=1e-10)
        speed[k] = w
        fuel[k] = n_engines * fuel_k * (p_e + (fric0 + fric1 * w) * w)
    return fuel, speed, (GENSET_GRID - 1) / grid[-1]


def _pack_diesel_electric(veh):
    fuel, speed, inv_dx = genset_tables(veh.engine, veh.n_engines, veh.generator_efficiency)
    fields = _simple_body(veh, veh.wheel_power_max_w, 0.0, veh.brake_decel_m_s2, supply=SRC_GENSET,
                          generator_efficiency=veh.generator_efficiency, genset_inv_step_1_w=inv_dx)
    engine = make(Engine, idle_speed_rad_s=veh.engine.idle_speed_rpm * RPM)
    return make_vehicle(SIMPLE, **fields, engine=engine, genset_fuel_kg_s=_f64(fuel), genset_speed_rad_s=_f64(speed))


EFFORT_GRID_MAX = 4000  # most intervals of the effort table (a curve whose points are off every coarser grid)


def effort_table(speeds_m_s, forces_n):
    """The effort curve on a uniform speed grid from 0 to its last point: (forces [N], 1 / step [s/m]).

    The grid is the coarsest of at most EFFORT_GRID_MAX intervals that has every point of the curve
    on a node (a curve given every 1 km/h, or at any speeds that are multiples of one step), so the
    table is the curve exactly (linear between its points, constant beyond its ends, like
    ``numpy.interp``); a curve without such a grid is sampled at EFFORT_GRID_MAX intervals (error at
    a kink below a quarter of the slope change x the step). A one-point curve is a constant.
    """
    v = np.asarray(speeds_m_s, dtype=np.float64)
    f = np.asarray(forces_n, dtype=np.float64)
    v_end = float(v[-1])
    if v_end <= 0.0:
        return _f64(np.full(2, f[-1])), 1.0
    grid, inv_step = uniform_axis(v, EFFORT_GRID_MAX)
    n = grid.size - 1
    tab = np.interp(grid, v, f)
    if n < EFFORT_GRID_MAX:
        # the points themselves, not their interpolation at a node rounded a hair off them
        tab[np.round(v / v_end * n).astype(np.int64)] = f
    return _f64(tab), inv_step


EFFMAP_GRID_MAX = 200  # most intervals per axis of the efficiency-map table


def uniform_axis(points, n_max):
    """The nodes 0, h, 2 h, ..., x_end of the coarsest uniform grid of at most ``n_max`` intervals with
    every point of the strictly increasing ``points`` on a node (else ``n_max`` intervals), and 1 / h."""
    x = np.asarray(points, dtype=np.float64)
    x_end = float(x[-1])
    if x_end <= 0.0:
        return np.array([0.0, 1.0]), 1.0
    r = x / x_end
    n = n_max
    for m in range(1, n_max + 1):
        u = r * m
        if np.all(np.abs(u - np.round(u)) <= 1e-9 * m):
            n = m
            break
    return np.arange(n + 1) * (x_end / n), n / x_end


def efficiency_map_table(emap):
    """An :class:`~fastrail.vehicles.maps.EfficiencyMap` on uniform grids from 0 (``uniform_axis``):
    (row-major table, 1 / speed step [s/m], 1 / effort step [1/N], efforts per row). Its nodes hold the
    map's bilinear values, so the table is the map exactly where its axes lie on the grids (else it is
    sampled at EFFMAP_GRID_MAX intervals per axis); a constant map is that constant at every node."""
    v, inv_dv = uniform_axis(emap.speeds_m_s, EFFMAP_GRID_MAX)
    f, inv_df = uniform_axis(emap.efforts_n, EFFMAP_GRID_MAX)
    tab = emap.at(v[:, None], f[None, :])
    return _f64(np.ravel(tab)), inv_dv, inv_df, f.size


def _pack_tractive_effort(veh):
    """The simple family with the effort curve as the traction limit: the force cap is the curve's
    maximum (the adhesion limit it encodes) and there is no separate power cap."""
    f = veh.effort_forces_n
    tab, inv_dv = effort_table(veh.effort_speeds_m_s, f)
    body = _body(veh, brake_decel_m_s2=veh.brake_decel_m_s2, n_units=1.0, adhesion_force_max_n=float(f.max()),
                 accel_max_m_s2=1e9 if math.isinf(veh.accel_max_m_s2) else veh.accel_max_m_s2,
                 res_const_n=veh.davis_a_n, res_linear_n_s_m=veh.davis_b_n_s_m, res_quad_n_s2_m2=veh.davis_c_n_s2_m2)
    # the map is read where one is given (effmap_on); a constant efficiency packs its one-node map unread
    etab, inv_ev, inv_ef, n_ef = efficiency_map_table(veh.efficiency_table)
    drive = make(Drive, force_max_n=float(f.max()), power_max_w=math.inf,
                 efficiency=etab[0] if veh.efficiency is None else veh.efficiency,
                 regen_share=veh.regen_fraction, effort_inv_step_s_m=inv_dv, effmap_inv_step_s_m=inv_ev,
                 effmap_inv_step_1_n=inv_ef, effmap_n_efforts=n_ef,
                 effmap_on=0 if veh.efficiency_map is None else 1)
    fields = dict(body=body, effort_force_n=tab, efficiency_map=etab)
    if getattr(veh, "engine", None) is not None:
        # a diesel with an engine fuel map: the diesel-electric vehicle's generator-set mechanism, with
        # the engine power (wheel power / efficiency + auxiliaries) in place of the electrical power
        fuel, speed, inv_dp = engine_fuel_tables(veh)
        drive = drive._replace(supply=SRC_GENSET, generator_efficiency=1.0, aux_power_w=veh.aux_power_w,
                               genset_inv_step_1_w=inv_dp)
        fields.update(genset_fuel_kg_s=fuel, genset_speed_rad_s=speed)
    return make_vehicle(SIMPLE, effort_curve=True, drive=drive, **fields)


def engine_fuel_tables(veh):
    """A diesel tractive-effort vehicle's fuel rate [kg/s] over engine power on a uniform grid from 0 to
    GENSET_SPAN x the largest power its curve can demand (at least the map's last power), the fuel map
    continued beyond its last point along its last segment; an engine speed table of zeros (the map has
    no engine speeds: the records show speed and torque 0, not known); 1 / the grid step [1/W]."""
    p_top = max(veh.engine.power_w[-1], GENSET_SPAN * veh.max_engine_power_w())
    grid = np.linspace(0.0, p_top, GENSET_GRID)
    return _f64(veh.engine.fuel_rate_kg_s(grid)), _f64(np.zeros(GENSET_GRID)), (GENSET_GRID - 1) / p_top


class ConverterModel:
    """Torque ratio TR(nu) and pump capacity lambda(nu) [N m / (rad/s)^2] of a torque converter.

    Pump torque T_p = lambda(nu) * w_e^2, turbine torque T_t = TR(nu) * T_p, nu = w_t / w_e.
    """

    def __init__(self, engine, gearbox, converter, aux_mech_w=None, shaft_efficiency=1.0):
        c = converter
        self.engine, self.gearbox, self.converter = engine, gearbox, converter
        # the converter's capacity is hardware: scaled once, from the diesel's stall point
        self.aux_w = engine.aux_const_w
        self.shaft_eff = 1.0
        self.nu_tr = np.array(c.speed_ratio)
        self.tr = np.array(c.torque_ratio)
        self.nu_cap_pts = np.array(c.capacity_speed_ratio)
        self.cap_rel = np.array(c.capacity_relative)
        w_stall = c.stall_speed_rpm * RPM
        t_stall = self.available(w_stall)
        if t_stall <= 0.0:
            raise FastrailError("converter.stall_speed_rpm: the engine has no torque to spare there")
        self.scale = t_stall / (self.cap_rel[0] * w_stall**2)
        zero = self.nu_cap_pts[self.cap_rel <= 0.0]
        nu_zero = float(zero[0]) if zero.size else 1.0
        self.nu_cap = min(0.95, 0.98 * nu_zero)
        # a hybrid's engine carries only the mechanical auxiliaries and drives through clutch C1
        self.aux_w = engine.aux_const_w if aux_mech_w is None else aux_mech_w
        self.shaft_eff = shaft_efficiency
        if self.nu_cap <= c.lockup_speed_ratio:
            raise FastrailError(
                f"converter.lockup_speed_ratio = {c.lockup_speed_ratio:g} must be below the speed ratio "
                f"where the capacity vanishes ({nu_zero:g})"
            )

    def torque_ratio(self, nu):
        return np.interp(nu, self.nu_tr, self.tr)

    def capacity(self, nu):
        return self.scale * np.interp(nu, self.nu_cap_pts, self.cap_rel)

    def available(self, w_e):
        """Engine torque left for the gearbox input at ``w_e`` after the auxiliaries (eq. 1)."""
        e = self.engine
        if w_e > e.max_speed_rpm * RPM:
            return 0.0
        t = self.shaft_eff * ((1.0 - e.aux_cooling_share) * e.full_load_torque_at(w_e / RPM) - self.aux_w / w_e)
        return float(min(max(t, 0.0), self.gearbox.input_torque_max_nm))

    def full_load_point(self, w_t):
        """(engine speed, speed ratio, turbine torque) at full load with the turbine at ``w_t``."""
        e = self.engine
        w_lo = max(e.idle_speed_rpm * RPM, w_t / self.nu_cap)
        w_hi = e.max_speed_rpm * RPM

        def excess(w_e):
            return float(self.capacity(w_t / w_e) * w_e**2 - self.available(w_e))

        w_idle = e.idle_speed_rpm * RPM
        if excess(w_lo) >= 0.0 and w_lo == w_idle and w_t > 0.0:
            return self._idle_point(w_t, w_idle)
        if excess(w_lo) >= 0.0:
            w_e = w_lo
        elif excess(w_hi) <= 0.0:
            w_e = w_hi
        else:
            w_e = brentq(excess, w_lo, w_hi, xtol=1e-12, rtol=1e-14, maxiter=200)
        nu = w_t / w_e
        t_p = min(float(self.capacity(nu) * w_e**2), self.available(w_e))
        return w_e, nu, float(self.torque_ratio(nu) * t_p)

    def _idle_point(self, w_t, w_idle):
        """Full load where the converter would pull the engine below idle (a large auxiliary load or
        capacity): the engine gives A = available(idle), and the kernel, which inverts the converter
        at its natural point for the pump torque (speed sqrt(A / lambda) < idle) before lifting the
        engine to idle, must find exactly A again -- so the turbine torque is TR at that natural
        point times A (a fuzz finding: TR at idle speed overstated it by 0.2 %)."""
        a = self.available(w_idle)
        if a <= 0.0:
            return w_idle, w_t / w_idle, 0.0

        def gap(nu):
            return nu - w_t * math.sqrt(self.capacity(nu) / a)

        nu_lo = min(w_t / w_idle, self.nu_cap)
        if gap(self.nu_cap) <= 0.0:
            nu = self.nu_cap
        elif gap(nu_lo) >= 0.0:
            nu = nu_lo
        else:
            nu = brentq(gap, nu_lo, self.nu_cap, xtol=1e-14, rtol=1e-14, maxiter=200)
        return w_idle, nu, float(self.torque_ratio(nu) * a)

    def lockup_turbine_speed(self):
        """Turbine speed at which the full-load speed ratio reaches the lock-up ratio [rad/s]."""
        nu_lu = self.converter.lockup_speed_ratio
        w_hi = self.engine.max_speed_rpm * RPM * self.nu_cap

        def gap(w_t):
            return self.full_load_point(w_t)[1] - nu_lu

        if gap(w_hi) < 0.0:
            raise FastrailError("converter: the lock-up speed ratio is never reached at full load")
        return brentq(gap, 1e-6, w_hi, xtol=1e-10, maxiter=200)


def _pack_hydro(veh, aux_mech_w=None, shaft_efficiency=None, family=DIESEL, **extra):
    """The diesel record; a hybrid passes its mechanical share of P_aux,c, clutch C1's efficiency,
    its family and its M/G and battery (``extra``). The diesel's own clutch C by default."""
    if shaft_efficiency is None:
        shaft_efficiency = veh.clutch_efficiency
    e, g = veh.engine, veh.gearbox
    aux_w = e.aux_const_w if aux_mech_w is None else aux_mech_w
    body = _body(veh, brake_decel_m_s2=veh.brake_decel_m_s2, n_units=veh.n_units,
                 adhesion_force_max_n=veh.traction_force_max_n, accel_max_m_s2=veh.accel_max_m_s2,
                 res_const_n=veh.rolling_coefficient * veh.mass_kg * GRAVITY_M_S2, res_linear_n_s_m=0.0,
                 res_quad_n_s2_m2=0.5 * veh.air_density_kg_m3 * veh.drag_coefficient * veh.frontal_area_m2)
    # P_fric = fmep * V_d * n / 120 with n in rpm = fmep * V_d * w / (4 pi)
    engine = make(Engine, aux_power_w=aux_w, aux_cooling_share=e.aux_cooling_share,
                  idle_speed_rad_s=e.idle_speed_rpm * RPM, max_speed_rad_s=e.max_speed_rpm * RPM,
                  fuel_k_kg_j=1.0 / (e.indicated_efficiency * e.fuel_lhv_j_kg),
                  friction_nm=e.fmep_const_pa * e.displacement_m3 / (4.0 * math.pi),
                  friction_nm_s_rad=e.fmep_per_krpm_pa / (1000.0 * RPM) * e.displacement_m3 / (4.0 * math.pi),
                  full_load_inv_step_s_rad=1.0 / (TQ_STEP_RPM * RPM))
    n_tq = int(math.ceil(e.max_speed_rpm / TQ_STEP_RPM)) + 1
    tq_t = np.interp(np.arange(n_tq) * TQ_STEP_RPM, e.full_load_speed_rpm, e.full_load_torque_nm)
    w_nodes = np.maximum(np.arange(n_tq) * TQ_STEP_RPM * RPM, 0.5 * e.idle_speed_rpm * RPM)
    av_t = shaft_efficiency * ((1.0 - e.aux_cooling_share) * tq_t - aux_w / w_nodes)
    nu_cap, w_lock, ct_inv, cy_inv, ct_t, c_tr, c_trl = _converter_tables(veh.engine, g, veh.converter, aux_mech_w,
                                                                         shaft_efficiency)
    up_part, up_full = (x * RPM for x in g.upshift_rpm)
    dn_part, dn_full = (x * RPM for x in g.downshift_rpm)
    transmission = make(Transmission, wheel_radius_m=veh.wheel_radius_m, axle_ratio=veh.axle_ratio,
                        axle_efficiency=veh.axle_efficiency, input_torque_max_nm=g.input_torque_max_nm,
                        n_gears=len(g.ratios), lockup_turbine_speed_rad_s=w_lock, upshift_part_rad_s=up_part,
                        upshift_full_rad_s=up_full, downshift_part_rad_s=dn_part, downshift_full_rad_s=dn_full,
                        converter_speed_ratio_max=nu_cap, converter_torque_inv_step_s_rad=ct_inv,
                        converter_y_inv_step=cy_inv, clutch_efficiency=shaft_efficiency)
    ratios = np.array(g.ratios)
    kw = veh.axle_ratio * ratios / veh.wheel_radius_m
    kf = ratios * np.array(g.efficiencies) * veh.axle_ratio * veh.axle_efficiency / veh.wheel_radius_m
    return make_vehicle(family, body=body, engine=engine, transmission=transmission, gear_turbine_speed=_f64(kw),
                        gear_wheel_force=_f64(kf), full_load_torque_nm=_f64(tq_t), available_torque_nm=_f64(av_t),
                        converter_turbine_torque_nm=_f64(ct_t), converter_torque_ratio=_f64(c_tr),
                        converter_tr_capacity=_f64(c_trl), **extra)


@functools.lru_cache(maxsize=64)
def _converter_tables(engine, gearbox, converter, aux_mech_w, shaft_efficiency):
    """Converter tables (the costly part of packing: nested root finds), shared by every vehicle
    with the same engine, gearbox and converter -- a sweep over mass or resistance reuses them."""

    conv = ConverterModel(engine, gearbox, converter, aux_mech_w, shaft_efficiency)
    w_lock = conv.lockup_turbine_speed()
    ct_w = np.linspace(0.0, w_lock, CT_GRID)
    ct_t = np.array([conv.full_load_point(w)[2] for w in ct_w])
    # inversion: y(nu) = nu / sqrt(TR * lambda) rises with nu; sample nu(y) on a uniform y grid
    nu_f = np.linspace(0.0, conv.nu_cap, _NU_FINE)
    y_f = nu_f / np.sqrt(conv.torque_ratio(nu_f) * conv.capacity(nu_f))
    if np.any(np.diff(y_f) <= 0.0):
        raise FastrailError("converter tables: w_t / sqrt(T_t) must rise with the speed ratio "
                            "(converter.capacity_relative falls too steeply)")
    y_u = np.linspace(0.0, y_f[-1], CY_GRID)
    nu_u = np.interp(y_u, y_f, nu_f)
    c_tr = conv.torque_ratio(nu_u)
    c_trl = c_tr * conv.capacity(nu_u)
    for arr in (ct_t, c_tr, c_trl):
        arr.setflags(write=False)
    return conv.nu_cap, w_lock, (CT_GRID - 1) / w_lock, (CY_GRID - 1) / y_f[-1], ct_t, c_tr, c_trl


OCV_GRID = 201  # nodes of the battery's open-circuit voltage table over SOC in [0, 1]


def _pack_hybrid(veh):
    """The diesel record with the hybrid's mass, auxiliaries split by eq. (8), M/G and battery."""
    diesel = veh.as_diesel()
    if not veh.mg_enabled:
        return _pack_hydro(diesel)  # purely diesel-driven: every auxiliary mechanical
    mg, bat = veh.motor_generator, veh.battery
    p_el = veh.aux_electric_share * diesel.engine.aux_const_w
    fuel_k = 1.0 / (diesel.engine.indicated_efficiency * diesel.engine.fuel_lhv_j_kg)
    motor_generator = make(
        MotorGenerator, torque_max_nm=mg.torque_max_nm, power_max_w=mg.power_max_w,
        speed_max_rad_s=mg.speed_max_rpm * RPM, loss_copper_w_per_nm2=mg.loss_copper_w_per_nm2,
        loss_iron_w_s=mg.loss_iron_w_s, loss_constant_w=mg.loss_constant_w,
        converter_efficiency=mg.converter_efficiency, clutch_engine_efficiency=mg.clutch_engine_efficiency,
        clutch_mg_efficiency=mg.clutch_mg_efficiency, aux_electric_w=p_el, strategy=STRATEGY_CODES[veh.strategy],
        # ECMS: a joule from the battery is worth, at x = 0, what a joule of shaft power costs the engine
        ecms_s0_kg_j=fuel_k / (mg.clutch_engine_efficiency * (1.0 - diesel.engine.aux_cooling_share)))
    return _pack_hydro(diesel, aux_mech_w=diesel.engine.aux_const_w - p_el,
                       shaft_efficiency=mg.clutch_engine_efficiency, family=HYBRID, mg=motor_generator,
                       **_battery(bat))


@by_identity()
def pack_section(section):
    """The packed :class:`~fastrail.kernels.section_records.PaperSection` of a :class:`fastrail.track.Section`,
    cached by identity (sections are frozen): a library call then passes the same record every time,
    and ``kernels.entry`` calls the compiled run without typing it again."""
    return PaperSection(
        _f64(section.limit_x_m), _f64(section.limit_v_m_s), _f64(section.grade_x_m),
        _f64(section.grade), _f64(section.target_x_m), _f64(section.target_v_m_s),
        _f64([section.v_start_m_s]),
    )


def max_steps_for(section):
    """Step cap of one section: generous for any sane run (mean speed >= 0.25 m/s), never unbounded."""
    return int(600 + 4.0 * section.length_m)
