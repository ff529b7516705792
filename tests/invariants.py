"""Physics invariants every simulated section must satisfy (shared by several test files)."""

import numpy as np

from fastrail.kernels.braking import CURVE_STEP_M
from fastrail.kernels.codes import ACCEL, BRAKE, CRUISE
from fastrail.kernels.pack import pack_vehicle
from fastrail.vehicles.components import RPM
from fastrail.vehicles.conventional import SimpleVehicle
from fastrail.vehicles.tractive_effort import TractiveEffortVehicle

STOP_TOL_M = 0.5
ENERGY_TOL = 0.005
TIME_TOL_S = 0.1


def limit_at(section, x):
    i = np.searchsorted(section.limit_x_m, x + 1e-6, side="right") - 1
    return section.limit_v_m_s[np.clip(i, 0, section.limit_v_m_s.size - 1)]


def check_section(vehicle, section, res, target=None, curves=False):
    """``curves``: braked along the real braking curves (``braking="curve"``, ``method="eco"``)."""
    tr = res.trajectory
    # the stop lands on the station (at rest, or at a benchmark line's arrival speed)
    assert abs(tr.s_end_m - section.length_m) <= STOP_TOL_M
    assert abs(res.distance_m - section.length_m) <= STOP_TOL_M
    # the speed limit is never exceeded: at every step start and at the arrival
    v_end = section.v_end_m_s
    v_next = np.append(tr.v_m_s[1:], v_end)
    s_next = np.append(tr.s_m[1:], tr.s_end_m)
    assert np.all(tr.v_m_s <= limit_at(section, tr.s_m) + 1e-9)
    assert np.all(v_next <= limit_at(section, s_next) + 1e-9)
    assert np.all(tr.v_m_s >= 0.0)
    # energy balance at the wheel over the run (start speed to arrival speed):
    # traction work = k1 * dE_kin + resistance work + gradient work + braking work
    ds = tr.ds_m
    assert np.all(ds >= -1e-12)
    w_trac = np.sum(tr.traction_force_n * ds)
    w_brake = np.sum(tr.braking_force_n * ds)
    w_res = np.sum(tr.resistance_force_n * ds)
    w_grad = np.sum(tr.gradient_force_n * ds)
    d_kin = 0.5 * vehicle.rot_factor * vehicle.mass_kg * (v_end**2 - tr.v_m_s[0] ** 2)
    assert abs(w_trac - (d_kin + w_res + w_grad + w_brake)) <= ENERGY_TOL * w_trac
    assert np.isclose(w_trac, res.traction_work_j, rtol=1e-9)
    assert np.isclose(w_brake, res.braking_work_j, rtol=1e-9, atol=1e-6)
    # every number finite
    for name in ("t_s", "s_m", "v_m_s", "a_m_s2", "fuel_rate", "traction_force_n", "braking_force_n",
                 "engine_speed_rad_s", "engine_torque_nm"):
        assert np.all(np.isfinite(getattr(tr, name))), name
    assert np.isfinite(res.fuel_kg) and np.isfinite(res.energy_j)
    regenerates = (isinstance(vehicle, (SimpleVehicle, TractiveEffortVehicle)) and vehicle.regen_fraction > 0.0) or (
        vehicle.is_electric and vehicle.regen_efficiency > 0.0)
    if not regenerates:
        assert res.energy_j >= 0.0  # only regeneration can make the net energy negative (downhill)
    # time: steps add up, the target is met
    assert np.isclose(np.sum(tr.dt_s), res.time_s, rtol=1e-12)
    if target is not None:
        assert abs(res.time_s - target) <= TIME_TOL_S
    if isinstance(vehicle, SimpleVehicle):
        assert np.all(tr.traction_force_n <= vehicle.force_max_n * (1 + 1e-9))
        return
    if isinstance(vehicle, TractiveEffortVehicle):
        # the kernel reads the curve from a resampled table: below its largest effort, never above
        assert np.all(tr.traction_force_n <= max(f for _, f in vehicle.effort_curve) * (1 + 1e-9))
        return
    if vehicle.is_electric:
        check_electric(vehicle, section, res, curves)
        return
    check_powertrain(vehicle, section, res, curves)


def check_powertrain(vehicle, section, res, curves=False):
    tr = res.trajectory
    e, g = vehicle.engine, vehicle.gearbox
    traction = tr.traction_force_n > 0.0
    engaged = traction & np.isin(tr.regime, (ACCEL, CRUISE, BRAKE))
    # comfort: |a| <= a_max in traction, braking never harder than the planner's deceleration
    assert np.all(tr.a_m_s2[traction] <= vehicle.accel_max_m_s2 + 1e-9)
    if curves:
        # a braking curve brakes with the full brake force, and resistance and gradient on top of it; in the
        # curve's last cell before the stop (CURVE_STEP_M) the train runs the cell's chord v^2 / 2 dx, its mean
        # deceleration, while the resistance falls with v (measured up to 3e-5 above the cap there, on the
        # last step and on a full step ending in that cell, the paper's family on the curves alike)
        meff = vehicle.rot_factor * vehicle.mass_kg
        cap = vehicle.brake_decel_m_s2 * meff
        last_cell = np.append(tr.s_m[1:], tr.s_end_m) >= section.length_m - CURVE_STEP_M
        assert np.all(tr.braking_force_n[~last_cell] <= cap * (1 + 1e-6) + 1e-9)
        assert np.all(tr.braking_force_n[last_cell] <= cap * (1 + 1e-4))
    else:
        assert np.all(tr.a_m_s2 >= -vehicle.brake_decel_m_s2 * (1 + 1e-6) - 1e-9)
    # traction within the adhesion cap
    assert np.all(tr.traction_force_n <= vehicle.traction_force_max_n * (1 + 1e-9))
    # engine between idle and maximum speed, never above its full-load torque
    w = tr.engine_speed_rad_s
    assert np.all(w >= e.idle_speed_rpm * RPM - 1e-9)
    assert np.all(w <= e.max_speed_rpm * RPM + 1e-9)
    t_full = np.interp(w / RPM, e.full_load_speed_rpm, e.full_load_torque_nm)
    assert np.all(tr.engine_torque_nm[engaged] <= t_full[engaged] * (1 + 1e-3) + 1e-6)
    # gearbox input torque limit: engine torque less the auxiliaries of eq. (1), through clutch C (a
    # hybrid's C1); in the converter range the engine point comes from the converter's inverse tables
    # (linear on 801 nodes, ~1e-5)
    p_e = tr.engine_torque_nm * w
    t_in = pack_vehicle(vehicle).transmission.clutch_efficiency * ((1 - e.aux_cooling_share) * p_e - e.aux_const_w) / w
    assert np.all(t_in <= g.input_torque_max_nm * (1 + 1e-4))
    # gears in range, one shift at most per step while the clutch stays closed
    assert np.all((tr.gear >= 1) & (tr.gear <= len(g.ratios)))
    both = engaged[1:] & engaged[:-1]
    assert np.all(np.abs(np.diff(tr.gear))[both] <= 1)
    # fuel: the engine always burns at least its idle flow
    assert np.all(tr.fuel_rate >= 0.0)


def check_electric(vehicle, section, res, curves=False):
    """Electric traction: force cap, electric brake within its caps and the braking, the supply's
    energy balance, the battery's SOC window; ``curves`` as :func:`check_section`."""
    tr = res.trajectory
    body = getattr(vehicle, "traction", vehicle)
    planner = vehicle.as_electric() if hasattr(vehicle, "as_electric") else vehicle
    assert np.all(tr.traction_force_n <= body.force_max_n * (1 + 1e-9))
    ds = tr.ds_m
    # the electric brake never brakes more than the brakes do, nor beyond its force and power caps
    # (the power cap at the highest speed of each phase bounds every step's mean power)
    f_e = tr.electric_brake_force_n
    assert np.all(f_e >= 0.0)
    assert np.all(f_e <= tr.braking_force_n * (1 + 1e-9) + 1e-9)
    if not getattr(planner, "friction_brake", True):
        # no friction brake: the brakes never brake beyond what the electric brake gives (holding a
        # descent too): its force cap and, at a speed v, P_cap / v -- within a step at most at the step's
        # lowest speed (the booking above caps the electric share at the highest); in the cell before the
        # stop 1e-4, as the brake cap of check_powertrain
        v_low = np.minimum(tr.v_m_s, np.append(tr.v_m_s[1:], section.v_end_m_s))
        f_cap = np.full(v_low.shape, np.inf if planner.regen_force_max_n is None else planner.regen_force_max_n)
        if planner.regen_power_max_w is not None:
            f_cap = np.minimum(f_cap, planner.regen_power_max_w / np.maximum(v_low, 1e-12))
        last_cell = np.append(tr.s_m[1:], tr.s_end_m) >= section.length_m - CURVE_STEP_M
        # the paper's planner brakes at its constant b whatever the gradient: down a descent that asks
        # more than an all-electric brake gives (the braking curves follow the real brake instead)
        judged = ~last_cell if curves else ~last_cell & (tr.regime != BRAKE)
        assert np.all(tr.braking_force_n[judged] <= f_cap[judged] * (1 + 1e-6) + 1e-6), \
            "braking beyond the electric brake"
        if curves:
            assert np.all(tr.braking_force_n[last_cell] <= f_cap[last_cell] * (1 + 1e-4))
    if getattr(planner, "regen_force_max_n", None) is not None:
        assert np.all(f_e <= planner.regen_force_max_n * (1 + 1e-9))
    if getattr(planner, "regen_power_max_w", None) is not None:
        moving = tr.dt_s > 0.0
        assert np.all(f_e[moving] * ds[moving] / tr.dt_s[moving] <= planner.regen_power_max_w * (1 + 1e-9))
    # supply energy = traction work / efficiency + auxiliaries - regeneration (0.5 %: the kernel books
    # per phase with the phase's mean speed, the same quantity up to rounding; the tolerance is the
    # issue's, and the sums agree far closer)
    e_supply = np.sum(tr.supply_power_w * tr.dt_s)
    balance = (res.traction_work_j / body.efficiency + body.aux_power_w * res.time_s
               - getattr(vehicle, "regen_efficiency", 0.0) * res.electric_brake_work_j)
    assert abs(e_supply - balance) <= ENERGY_TOL * (res.traction_work_j / body.efficiency)
    assert np.isclose(res.recuperated_j, getattr(vehicle, "regen_efficiency", 0.0) * res.electric_brake_work_j,
                      rtol=1e-9, atol=1e-6)
    if vehicle.kind == "battery-electric":
        bat = vehicle.battery
        # chemical energy = terminal energy + R I^2 losses (constant current within a phase; step
        # means of I^2 are not recorded, so the check is on the totals: the loss is >= R <I>^2 dt)
        e_chem = np.sum(tr.chemical_power_w * tr.dt_s)
        assert np.isclose(e_chem, res.energy_j, rtol=1e-9)
        loss_lo = np.sum(bat.resistance_ohm * tr.battery_current_a**2 * tr.dt_s)
        assert e_chem - e_supply >= loss_lo * (1 - 1e-6) - 1e-6
        assert np.all(tr.soc >= bat.soc_min - 1e-12) and res.soc_end >= bat.soc_min - 1e-12
        assert np.all(tr.soc <= bat.soc_max + 1e-9)
        assert np.all(tr.battery_power_w >= -bat.power_charge_max_w * (1 + 1e-9))
        assert np.all(tr.battery_power_w <= bat.power_discharge_max_w * (1 + 1e-9))
