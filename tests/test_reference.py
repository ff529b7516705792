"""Kernel and plain-Python twin (``fastrail.testing.twin``) agree to 1e-9 on every output and record row.

The twin is the executable specification of the step loop (``fastrail.kernels.section``): a change
to the model made in one of them and not the other fails here. The searches (``kernels.search``)
have no twin; ``tests/test_search_oracles.py`` checks them against scipy and brute-force oracles. Each targeted case also checks that it exercises what its name
says (converter, lock-up, adhesion cap, SOC floor, M/G torque limit, ...), so that a change of the
model cannot empty it silently.

Regressions K1-K4 (the section at the end): four kernel bugs the twin's author found -- free
coasting that recuperated by rounding, clutch C1 counted twice in the charging cap, energy from
nowhere when braking weakly at the SOC floor, the mode at x = 1 decided by rounding -- now fixed
in the kernel; the tests hold kernel and twin equal there.
"""

import dataclasses
import math

import numba
import numpy as np
import pytest

import fastrail
from conftest import simple_vehicle
from fastrail.testing import twin as ref
from fastrail.kernels.codes import (
    ACCEL,
    BRAKE,
    COAST,
    CRUISE,
    OK,
    STALL,
    STEP_CAP,
)
from fastrail.kernels.braking import time_to_distance
from fastrail.kernels import layout as L
from fastrail.kernels import section as kernel_section
from fastrail.kernels.params import RunTotals
from fastrail.kernels.pack import max_steps_for, pack_section, pack_vehicle
from fastrail.results import HYBRID_FIELDS, TRAJECTORY_FIELDS
from fastrail.track import KMH

RTOL = 1e-9
ATOL = 1e-9  # absolute floor for values that are 0 in one of them
# Electric step means [W, A] sum phases of both signs (a step that starts motoring and ends
# recuperating) and pass through zero; there rounding of the ~1e5 W terms leaves ~1e-10 absolute.
ATOL_ELECTRIC = 1e-6
NO_COAST = kernel_section.NO_COAST

VT642 = fastrail.load_vehicle("vt642")
MAINTALBAHN = fastrail.load_track("maintalbahn")

SIMPLE = simple_vehicle()
SIMPLE_REGEN = simple_vehicle(regen_fraction=0.3)


def with_gearbox(vehicle, **changes):
    return vehicle.replace(gearbox=dataclasses.replace(vehicle.gearbox, **changes))


def with_mg(vehicle, **changes):
    return vehicle.replace(motor_generator=dataclasses.replace(vehicle.motor_generator, **changes))


def with_battery(vehicle, **changes):
    return vehicle.replace(battery=dataclasses.replace(vehicle.battery, **changes))


HYBRID = fastrail.load_vehicle("vt642-hybrid")
SOC_START = HYBRID.battery.soc_start
SOC_MIN, SOC_MAX = HYBRID.battery.soc_min, HYBRID.battery.soc_max
C2 = HYBRID.motor_generator.clutch_mg_efficiency
# K2 cannot show with a lossless clutch C1 (the kernel's second factor is then 1): charging cases
# C1 is the diesel's clutch C (one model): lossless on both sides
LOSSLESS_C1 = HYBRID.replace(diesel=HYBRID.diesel.replace(clutch_efficiency=1.0),
                             motor_generator=dataclasses.replace(HYBRID.motor_generator, clutch_engine_efficiency=1.0))


def one_section(length_m, limits_kmh=((None, None, 100.0),), gradients=()):
    """The single section of a line from 0 to ``length_m``; ``None`` ends mean the line's ends."""
    limits = [(0.0 if a is None else a, length_m if b is None else b, v * KMH) for a, b, v in limits_kmh]
    track = fastrail.Track(stations_m=[0.0, length_m], speed_limits=limits, gradients=gradients,
                           return_journey=False)
    return track.sections[0]


def is_hybrid(vehicle):
    return isinstance(vehicle, fastrail.HybridVehicle) and vehicle.mg_enabled


# ---------------------------------------------------------------------------------------------
# the comparison


def default_soc(vehicle, soc0):
    """The kernel needs a number: the battery's start for a hybrid, the placeholder 0.5 otherwise."""
    if soc0 is not None:
        return soc0
    return vehicle.battery.soc_start if isinstance(vehicle, fastrail.HybridVehicle) else 0.5


def kernel_simulate(vehicle, section, p_va, s_cr, q, max_steps, x=0.0, soc0=0.5):
    rec = np.zeros((L.NREC, max_steps))
    totals = kernel_section.simulate(pack_vehicle(vehicle), pack_section(section), section.length_m, p_va,
                                     s_cr, q, x, soc0, max_steps, rec)
    return totals, rec[:, :totals.steps]




def assert_twin_matches(vehicle, section, p_va, s_cr, q=1.0, max_steps=None, x=0.0, soc0=None):
    """Run kernel and twin; assert they agree; return the twin's (totals, record)."""
    n = max_steps_for(section) if max_steps is None else max_steps
    soc0 = default_soc(vehicle, soc0)
    kernel, rec = kernel_simulate(vehicle, section, p_va, s_cr, q, n, x, soc0)
    totals, record = ref.simulate_reference(vehicle, section, p_va, s_cr, q, max_steps, x, soc0)
    assert type(totals) is type(kernel) is RunTotals
    assert (totals.status, totals.steps) == (kernel.status, kernel.steps), "status and step count"
    for name in RunTotals._fields:
        np.testing.assert_allclose(getattr(totals, name), getattr(kernel, name), rtol=RTOL, atol=ATOL, err_msg=name)
    steps = kernel.steps
    fields = {**TRAJECTORY_FIELDS, **HYBRID_FIELDS} if is_hybrid(vehicle) else TRAJECTORY_FIELDS
    assert sorted(record) == sorted(fields)
    for name, (row, _unit) in fields.items():
        assert record[name].shape == (steps,), name
        atol = ATOL_ELECTRIC if name in HYBRID_FIELDS else ATOL
        np.testing.assert_allclose(record[name], rec[row], rtol=RTOL, atol=atol, err_msg=name)
    if not is_hybrid(vehicle):
        assert not rec[[row for row, _ in HYBRID_FIELDS.values()]].any(), "hybrid rows of another vehicle"
    return totals, record


def traction_steps(record):
    return record["traction_force_n"] > 0.0


# ---------------------------------------------------------------------------------------------
# the twin is independent


def test_planner_constants_are_the_kernels():
    assert ref.EPS_X == kernel_section.EPS_X
    assert ref.EPS_V == kernel_section.EPS_V
    assert ref.V_COAST_MIN == kernel_section.V_COAST_MIN
    assert ref.NO_COAST == kernel_section.NO_COAST


def test_twin_holds_no_compiled_function():
    dispatcher = numba.core.dispatcher.Dispatcher
    assert [name for name, value in vars(ref).items() if isinstance(value, dispatcher)] == []


def test_twin_derives_the_per_gear_factors_itself():
    packed = pack_vehicle(VT642)
    gears = ref.train_model(VT642).powertrain.gears
    np.testing.assert_allclose([g.turbine_speed_per_train_speed for g in gears], packed.gear_turbine_speed, rtol=1e-15)
    np.testing.assert_allclose([g.wheel_force_per_input_torque for g in gears], packed.gear_wheel_force, rtol=1e-15)


def test_twin_derives_the_hybrid_scalars_itself():
    packed = pack_vehicle(HYBRID)
    pt = ref.train_model(HYBRID).powertrain
    mg, battery = pt.mg, pt.battery
    derived = {("body", "mass_kg"): ref.train_model(HYBRID).mass_kg, ("engine", "aux_power_w"): pt.aux_power_w,
               ("mg", "aux_electric_w"): pt.aux_electric_w,
               ("mg", "clutch_engine_efficiency"): pt.clutch_efficiency,
               ("mg", "clutch_mg_efficiency"): pt.clutch_mg.efficiency, ("mg", "torque_max_nm"): mg.torque_max_nm,
               ("mg", "power_max_w"): mg.power_max_w, ("mg", "speed_max_rad_s"): mg.speed_max_rad_s,
               ("mg", "loss_copper_w_per_nm2"): mg.loss_copper_w_per_nm2, ("mg", "loss_iron_w_s"): mg.loss_iron_w_s,
               ("mg", "loss_constant_w"): mg.loss_constant_w, ("mg", "converter_efficiency"): mg.converter_efficiency,
               ("battery", "capacity_as"): battery.capacity_as, ("battery", "resistance_ohm"): battery.resistance_ohm,
               ("battery", "soc_min"): battery.soc_min, ("battery", "soc_max"): battery.soc_max,
               ("battery", "power_charge_max_w"): battery.power_charge_max_w,
               ("battery", "power_discharge_max_w"): battery.power_discharge_max_w,
               ("battery", "current_charge_max_a"): battery.current_charge_max_a,
               ("battery", "current_discharge_max_a"): battery.current_discharge_max_a}
    for (record, field), value in derived.items():
        assert value == pytest.approx(getattr(getattr(packed, record), field), rel=1e-15), (record, field)


def test_uniform_table_is_linear_interpolation_on_its_grid():
    p = pack_vehicle(HYBRID)
    eng, tr = p.engine, p.transmission
    tables = [(p.full_load_torque_nm, eng.full_load_inv_step_s_rad),
              (p.available_torque_nm, eng.full_load_inv_step_s_rad),
              (p.converter_turbine_torque_nm, tr.converter_torque_inv_step_s_rad),
              (p.converter_torque_ratio, tr.converter_y_inv_step), (p.converter_tr_capacity, tr.converter_y_inv_step),
              (p.ocv_v, p.battery.ocv_inv_step)]
    rng = np.random.default_rng(7)
    for values, inv_step in tables:
        table = ref.UniformTable.from_packed(values, inv_step)
        grid = np.arange(values.size) / inv_step
        x = np.concatenate([rng.uniform(-0.1, 1.1, 200) * grid[-1], grid, [0.0, grid[-1]]])
        np.testing.assert_allclose([table(v) for v in x], np.interp(x, grid, values), rtol=1e-12,
                                   atol=1e-9 * np.abs(values).max())


def test_kinematics_helpers_are_the_kernels():
    rng = np.random.default_rng(11)
    for _ in range(2000):
        s, v, a = rng.uniform(0.0, 5000.0), rng.uniform(0.0, 40.0), rng.uniform(-1.5, 1.5)
        b, tau = rng.uniform(0.1, 1.2), rng.uniform(0.0, 1.0)
        x, v_t = s + rng.exponential(30.0), rng.choice([0.0, rng.uniform(0.0, 30.0)])
        d = rng.exponential(20.0)
        assert ref.time_to_distance_s(v, a, d) == time_to_distance(v, a, d)
        assert (ref.braking_curve_crossing_s(s, v, a, b, x, v_t, tau)
                == kernel_section._curve_crossing(s, v, a, b, x, v_t, tau))


@pytest.mark.parametrize("vehicle", [VT642, HYBRID], ids=["diesel", "hybrid"])
def test_record_rows_is_the_kernel_layout(vehicle):
    section = one_section(500.0)
    soc0 = default_soc(vehicle, None)
    _totals, rec = kernel_simulate(vehicle, section, 1.0, NO_COAST, 1.0, max_steps_for(section), 0.5, soc0)
    _, record = ref.simulate_reference(vehicle, section, 1.0, NO_COAST, x=0.5, soc0=soc0)
    np.testing.assert_allclose(ref.record_rows(record), rec, rtol=RTOL, atol=ATOL_ELECTRIC)


# ---------------------------------------------------------------------------------------------
# the built-in vehicle on the built-in line


@pytest.mark.parametrize("index", range(len(MAINTALBAHN.sections)))
def test_maintalbahn_time_optimal(index):
    totals, record = assert_twin_matches(VT642, MAINTALBAHN.sections[index], 1.0, NO_COAST)
    assert totals.status == OK
    assert COAST not in record["regime"]


@pytest.mark.parametrize("index, p_va, s_cr_share", [
    (0, 0.5, 0.3), (2, 0.7, 0.5), (4, 0.35, 0.6), (7, 1.0, 0.4), (12, 0.45, 0.2), (13, 0.9, 0.7),
    (20, 0.6, 0.0), (25, 0.3, 0.5),
])
def test_maintalbahn_coasting(index, p_va, s_cr_share):
    section = MAINTALBAHN.sections[index]
    totals, record = assert_twin_matches(VT642, section, p_va, s_cr_share * section.length_m)
    assert totals.status == OK
    assert COAST in record["regime"]
    assert record["v_m_s"].max() <= p_va * VT642.speed_max_m_s + 1e-9


# ---------------------------------------------------------------------------------------------
# targeted cases: the diesel's powertrain


def test_standstill_start_runs_through_the_converter():
    _, record = assert_twin_matches(VT642, one_section(3000.0), 1.0, NO_COAST)
    pt = ref.train_model(VT642).powertrain
    assert record["v_m_s"][0] == 0.0 and record["gear"][0] == 1
    # the turbine stands, the engine turns well above idle: the converter at stall
    assert record["engine_speed_rad_s"][0] > 1.5 * pt.idle_speed_rad_s


def test_shifts_through_every_gear_and_locks_the_converter():
    _, record = assert_twin_matches(VT642, one_section(7000.0, ((None, None, 120.0),)), 1.0, NO_COAST)
    pt = ref.train_model(VT642).powertrain
    assert set(record["gear"][traction_steps(record)]) == {1, 2, 3, 4, 5, 6}
    first = (record["gear"] == 1) & traction_steps(record)
    turbine = pt.gears[0].turbine_speed_per_train_speed * record["v_m_s"][first]
    assert np.any(turbine < pt.lockup_turbine_speed_rad_s)  # converter
    assert np.any(turbine >= pt.lockup_turbine_speed_rad_s)  # locked, still in first gear


def test_part_load_shifts_while_cruising_in_a_hilly_run():
    section = one_section(9000.0, ((None, None, 90.0),), gradients=[(2000.0, 4000.0, 0.018),
                                                                     (4000.0, 6000.0, -0.012)])
    # v_d = 44.4 km/h: gears 3 and 4 (p_va 0.364-0.378 shift while cruising since the traction limit
    # at the mean speed (issue 13); 0.38, the value before, now holds 4th throughout)
    _, record = assert_twin_matches(VT642, section, 0.37, NO_COAST)
    cruising = (record["regime"] == CRUISE) & traction_steps(record)
    assert cruising.any()
    assert len(set(record["gear"][cruising])) >= 2  # the load changes the gear while cruising


def test_adhesion_cap_binds():
    vehicle = VT642.replace(accel_max_m_s2=1.5)  # the comfort limit no longer hides the cap
    _, record = assert_twin_matches(vehicle, one_section(2000.0), 1.0, NO_COAST)
    assert record["traction_force_n"][0] == pytest.approx(vehicle.traction_force_max_n, rel=1e-9)


def test_gearbox_input_torque_limit_binds():
    vehicle = with_gearbox(VT642, input_torque_max_nm=700.0)
    _, record = assert_twin_matches(vehicle, one_section(6000.0, ((None, None, 120.0),)), 1.0, NO_COAST)
    gears = ref.train_model(vehicle).powertrain.gears
    accel = (record["regime"] == ACCEL) & (record["gear"] >= 2)
    cap = [vehicle.n_units * 700.0 * gears[int(g) - 1].wheel_force_per_input_torque
           for g in record["gear"][accel]]
    assert np.any(np.isclose(record["traction_force_n"][accel], cap, rtol=1e-9))


def test_low_input_torque_limit_stalls_on_a_steep_start():
    vehicle = with_gearbox(VT642, input_torque_max_nm=300.0)
    totals, record = assert_twin_matches(vehicle, one_section(2000.0, gradients=[(0.0, 1000.0, 0.06)]), 1.0,
                                         NO_COAST)
    assert totals.status == STALL and totals.steps == 0 and record["t_s"].size == 0


# ---------------------------------------------------------------------------------------------
# targeted cases: the line and the planner


def test_uphill_and_downhill_where_cruising_needs_the_brake():
    section = one_section(9000.0, gradients=[(1000.0, 3500.0, 0.015), (4500.0, 8000.0, -0.02)])
    _, record = assert_twin_matches(VT642, section, 1.0, NO_COAST)
    downhill_cruise = (record["regime"] == CRUISE) & (record["gradient_force_n"] < 0.0)
    assert np.any(record["braking_force_n"][downhill_cruise] > 0.0)
    uphill_pull = traction_steps(record) & (record["gradient_force_n"] > 0.0)
    assert uphill_pull.any()


def test_coasting_downhill_holds_the_limit_with_the_brake():
    section = one_section(9000.0, gradients=[(4000.0, 8500.0, -0.02)])
    _, record = assert_twin_matches(VT642, section, 1.0, 3000.0)
    coast_braking = (record["regime"] == COAST) & (record["braking_force_n"] > 1.0)
    assert coast_braking.any()


def test_gradient_piece_starts_inside_steps():
    # pieces at odd positions: the forces change inside a step (the phase is cut there)
    section = one_section(5000.0, gradients=[(1234.5, 2345.6, 0.012), (2345.6, 3456.7, -0.015),
                                             (3456.7, 4000.1, 0.005)])
    _, record = assert_twin_matches(VT642, section, 0.8, 4200.0)
    held = record["gradient_force_n"]
    grades = {0.0, 0.012, -0.015, 0.005}
    pure = [VT642.mass_kg * 9.81 * g / math.sqrt(1 + g * g) for g in grades]
    mixed = ~np.any(np.isclose(held[:, None], np.array(pure)[None, :], rtol=1e-12, atol=1e-9), axis=1)
    assert mixed.any()  # some steps average two gradient pieces


def test_braking_to_a_lower_limit_ahead():
    section = one_section(6000.0, ((0.0, 2500.0, 100.0), (2500.0, 3500.0, 50.0), (3500.0, 6000.0, 80.0)))
    _, record = assert_twin_matches(VT642, section, 1.0, NO_COAST)
    before = (record["s_m"] < 2500.0) & (record["regime"] == BRAKE)
    assert before.any()
    in_zone = (record["s_m"] >= 2500.0) & (record["s_m"] < 3500.0)
    assert record["v_m_s"][in_zone].max() <= 50.0 * KMH + 1e-9


@pytest.mark.parametrize("length_m", [40.0, 150.0, 400.0])
def test_very_short_sections(length_m):
    totals, record = assert_twin_matches(VT642, one_section(length_m), 1.0, NO_COAST)
    assert totals.status == OK
    assert record["v_m_s"].max() < 100.0 * KMH  # never reaches the limit


@pytest.mark.parametrize("q", [0.4, 0.75])
def test_softer_braking(q):
    section = one_section(6000.0, ((0.0, 2500.0, 100.0), (2500.0, 3500.0, 50.0), (3500.0, 6000.0, 80.0)))
    _, record = assert_twin_matches(VT642, section, 0.9, 4500.0, q=q)
    braking = record["regime"] == BRAKE
    assert braking.any()
    assert record["a_m_s2"][braking].min() >= -q * VT642.brake_decel_m_s2 * (1 + 1e-6)
    assert_twin_matches(VT642, MAINTALBAHN.sections[3], 0.8, NO_COAST, q=q)


def test_step_cap():
    totals, record = assert_twin_matches(VT642, MAINTALBAHN.sections[2], 1.0, NO_COAST, max_steps=25)
    assert totals.status == STEP_CAP and totals.steps == 25 and record["t_s"].size == 25


# ---------------------------------------------------------------------------------------------
# the simple vehicle


def test_simple_vehicle_level_power_limited():
    vehicle = simple_vehicle(mass_kg=80000.0, force_max_n=90000.0, power_max_w=400e3)
    _, record = assert_twin_matches(vehicle, one_section(5000.0, ((None, None, 120.0),)), 1.0, NO_COAST)
    assert np.all(record["gear"] == 0)
    power_limited = record["v_m_s"] * record["traction_force_n"]
    assert np.any(np.isclose(power_limited, 400e3, rtol=0.02))


@pytest.mark.parametrize("vehicle", [SIMPLE, SIMPLE_REGEN], ids=["no-regen", "regen"])
def test_simple_vehicle_graded_coasting(vehicle):
    section = one_section(8000.0, ((0.0, 3000.0, 110.0), (3000.0, 4500.0, 60.0), (4500.0, 8000.0, 100.0)),
                          gradients=[(1000.0, 2500.0, 0.02), (5000.0, 7500.0, -0.015)])
    totals, record = assert_twin_matches(vehicle, section, 0.9, 5600.0)
    assert totals.status == OK and COAST in record["regime"] and BRAKE in record["regime"]


def test_simple_vehicle_stalls_mid_climb():
    # moves off on the level, runs out of force on the climb, rolls to a stop and stalls there
    vehicle = simple_vehicle(mass_kg=80000.0, force_max_n=60000.0, power_max_w=600e3)
    totals, record = assert_twin_matches(vehicle, one_section(3000.0, gradients=[(300.0, 2500.0, 0.08)]),
                                         1.0, NO_COAST)
    assert totals.status == STALL and totals.steps > 0


# ---------------------------------------------------------------------------------------------
# the parallel hybrid on the built-in line


@pytest.mark.parametrize("index, x, p_va, soc0", [
    (0, 0.0, 1.0, SOC_START), (2, 0.3, 0.8, 0.6), (4, 0.55, 1.0, SOC_START), (7, 0.8, 0.6, 0.75),
    (12, 1.0, 0.9, SOC_START), (16, 0.15, 0.45, 0.5), (21, 0.95, 1.0, 0.45), (25, 1.0, 0.7, 0.35),
])
def test_hybrid_maintalbahn(index, x, p_va, soc0):
    totals, record = assert_twin_matches(HYBRID, MAINTALBAHN.sections[index], p_va, NO_COAST, x=x, soc0=soc0)
    assert totals.status == OK and totals.recuperated_j > 0.0  # it arrived and recuperated
    assert set(np.unique(record["mode"])) <= {1, 2, 3, 4, 5, 6} and 6 in record["mode"]


@pytest.mark.parametrize("index, x, p_va", [(3, 1.4, 1.0), (10, 2.0, 0.8), (18, 1.05, 0.6)])
def test_hybrid_recuperation_cap_agrees(index, x, p_va):
    """x in (1, 2]: drive as at x = 1, recuperate the share 2 - x (the SOC balance on a descent)."""
    totals, record = assert_twin_matches(HYBRID, MAINTALBAHN.sections[index], p_va, NO_COAST, x=x, soc0=SOC_START)
    full, _ = assert_twin_matches(HYBRID, MAINTALBAHN.sections[index], p_va, NO_COAST, x=1.0, soc0=SOC_START)
    assert totals.status == OK and totals.time_s == full.time_s  # the trajectory never depends on x
    assert full.recuperated_j > 0.0 and totals.recuperated_j < full.recuperated_j
    assert totals.soc_end < full.soc_end


@pytest.mark.parametrize("index, x, p_va", [(1, -1.0, 1.0), (5, -0.6, 0.7), (9, -0.25, 0.5), (20, -0.85, 0.9)])
def test_hybrid_maintalbahn_charging(index, x, p_va):
    totals, record = assert_twin_matches(LOSSLESS_C1, MAINTALBAHN.sections[index], p_va, NO_COAST, x=x, soc0=0.5)
    assert 4 in record["mode"] and totals.soc_end > 0.5  # charged while pulling


def test_hybrid_with_the_mg_disabled_is_its_diesel():
    vehicle = HYBRID.replace(mg_enabled=False)
    section = MAINTALBAHN.sections[3]
    totals, record = assert_twin_matches(vehicle, section, 0.8, 0.6 * section.length_m, x=0.7, soc0=0.4)
    assert totals.soc_end == 0.4 and totals.recuperated_j == 0.0  # x and SOC ignored
    diesel, _ = assert_twin_matches(HYBRID.as_diesel(), section, 0.8, 0.6 * section.length_m)
    assert totals._replace(soc_end=None) == diesel._replace(soc_end=None)


# ---------------------------------------------------------------------------------------------
# targeted cases: the limits of the electric path


def hybrid_power_train(vehicle):
    return ref.train_model(vehicle).powertrain


def test_soc_floor_binds():
    # pure M/G drive from near the floor: the battery empties, then the engine feeds the electrical
    # auxiliaries through the M/G while pulling (mode 4)
    _, record = assert_twin_matches(HYBRID, MAINTALBAHN.sections[2], 1.0, NO_COAST, x=1.0, soc0=0.32)
    soc = record["soc"]
    assert soc.min() >= SOC_MIN - 1e-12
    at_floor = np.isclose(soc, SOC_MIN, rtol=0.0, atol=1e-12)
    assert at_floor.sum() > 10
    assert 4 in record["mode"][at_floor]
    assert np.all(record["battery_power_w"][at_floor & (record["mode"] == 4)] <= 1e-6)


def test_soc_floor_while_braking_in_the_converter():
    # 15 km/h: first gear below lock-up throughout, and at the floor the engine charges in traction
    # (mode 4); braking cannot recuperate through the converter, so it recuperates through the locked
    # gear that generates the most (a higher one: the M/G below engine idle, C1 open) and charges
    _, record = assert_twin_matches(HYBRID, one_section(300.0, ((None, None, 15.0),)), 1.0, NO_COAST, x=1.0,
                                    soc0=SOC_MIN)
    assert 4 in record["mode"] and 6 in record["mode"]
    assert np.all(record["battery_power_w"][record["mode"] == 6] < 0.0)


def test_soc_ceiling_binds_in_recuperation():
    _, record = assert_twin_matches(HYBRID, MAINTALBAHN.sections[4], 1.0, NO_COAST, x=0.0, soc0=0.79)
    soc = record["soc"]
    assert soc.max() <= SOC_MAX + 1e-12
    at_ceiling = np.isclose(soc, SOC_MAX, rtol=0.0, atol=1e-12)
    assert (at_ceiling & (record["mode"] == 6)).any()


def test_soc_ceiling_binds_while_charging():
    _, record = assert_twin_matches(LOSSLESS_C1, MAINTALBAHN.sections[4], 0.6, NO_COAST, x=-1.0, soc0=0.7)
    at_ceiling = np.isclose(record["soc"], SOC_MAX, rtol=0.0, atol=1e-12)
    assert (at_ceiling & (record["mode"] == 4)).any()


@pytest.mark.parametrize("limit, x", [("torque", 1.0), ("torque", -1.0), ("power", 1.0), ("power", -1.0)])
def test_mg_limit_binds(limit, x):
    changes = {"torque": dict(torque_max_nm=500.0), "power": dict(power_max_w=60e3)}[limit]
    vehicle = with_mg(LOSSLESS_C1, **changes)
    _, record = assert_twin_matches(vehicle, MAINTALBAHN.sections[0], 1.0, NO_COAST, x=x, soc0=0.55)
    pulling = traction_steps(record) & (record["mode"] >= 3)  # the engine runs: it turns with the M/G
    w = record["engine_speed_rad_s"][pulling]
    cap = 500.0 * w if limit == "torque" else np.full_like(w, 60e3)
    assert np.any(np.isclose(np.abs(record["mg_power_w"][pulling]), cap, rtol=1e-9))


@pytest.mark.parametrize("change, field, bound", [
    (dict(power_discharge_max_w=80e3), "battery_power_w", 80e3),
    (dict(current_discharge_max_a=120.0), "battery_current_a", 120.0),
    (dict(power_charge_max_w=60e3), "battery_power_w", -60e3),
    (dict(current_charge_max_a=90.0), "battery_current_a", -90.0),
], ids=["discharge-power", "discharge-current", "charge-power", "charge-current"])
def test_battery_limit_binds(change, field, bound):
    vehicle = with_battery(HYBRID, **change)
    _, record = assert_twin_matches(vehicle, MAINTALBAHN.sections[2], 1.0, NO_COAST, x=0.8, soc0=SOC_START)
    assert np.any(np.isclose(record[field], bound, rtol=1e-9))
    assert np.all(np.sign(bound) * record[field] <= abs(bound) * (1 + 1e-9))


def braking_demand(record, k):
    """The braking phase of step ``k`` of a twin record (one phase: the step's mean values)."""
    v0, a, dt = record["v_m_s"][k], record["a_m_s2"][k], record["dt_s"][k]
    return ref.PhaseDemand(gear=0, v_step_start_m_s=v0, wheel_force_n=-record["braking_force_n"][k], pulling=False,
                           distance_m=v0 * dt + 0.5 * a * dt * dt, duration_s=dt, v_phase_start_m_s=v0, a_m_s2=a)


@pytest.mark.parametrize("t_in_max", [1800.0, 900.0])
def test_gearbox_input_torque_limit_binds_in_recuperation(t_in_max):
    vehicle = HYBRID.replace(diesel=with_gearbox(HYBRID.diesel, input_torque_max_nm=t_in_max))
    _, record = assert_twin_matches(vehicle, MAINTALBAHN.sections[4], 1.0, NO_COAST, x=0.4, soc0=0.5)
    pt = hybrid_power_train(vehicle)
    recuperating = np.flatnonzero(record["mode"] == 6)
    # the M/G turns at the step's mean speed (one phase per braking step: v0 + a dt / 2); the gear from v0
    w_in = []
    for k in recuperating:
        demand = braking_demand(record, k)
        w_in.append(pt.turbine_speed_rad_s(pt.recuperation_gear(demand), demand.v_mean_m_s))
    cap = -t_in_max * np.array(w_in) * C2
    assert np.any(np.isclose(record["mg_power_w"][recuperating], cap, rtol=1e-9))
    assert np.all(record["mg_power_w"][recuperating] >= cap * (1 + 1e-9))


def test_engine_capacity_caps_charging():
    _, record = assert_twin_matches(LOSSLESS_C1, MAINTALBAHN.sections[0], 1.0, NO_COAST, x=-1.0, soc0=0.5)
    pt = hybrid_power_train(LOSSLESS_C1)
    # steps that charge throughout: the record's engine point is a step's last traction phase, and a
    # step that starts charging while cruising and ends accelerating at full load records the latter,
    # which lies up to a dt / (2 v) above the full-load curve (force from the step-start speed, the
    # engine at the mean speed: section.py's rule) -- that is the acceleration's lag, not the charging
    same_regime = np.append(record["regime"][1:] == record["regime"][:-1], True)
    charging = np.flatnonzero((record["mode"] == 4) & same_regime)
    full_load = np.array([pt.full_load_torque(w) for w in record["engine_speed_rad_s"][charging]])
    load = record["engine_torque_nm"][charging] / full_load
    assert np.any(np.isclose(load, 1.0, rtol=1e-6)) and load.max() <= 1.0 + 1e-6


# ---------------------------------------------------------------------------------------------
# random lines


def random_section_list(seed):
    """A seeded random line: 2-4 stations 300 m - 8 km apart, 2-5 limit pieces of 30-120 km/h,
    up to three gradient pieces within +-20 permille."""
    rng = np.random.default_rng(seed)
    stations = np.concatenate([[0.0], np.cumsum(rng.uniform(300.0, 8000.0, int(rng.integers(2, 5)) - 1))])
    end = stations[-1]
    edges = np.concatenate([[0.0], np.sort(rng.uniform(0.0, end, int(rng.integers(1, 5)))), [end]])
    limits = [(a, b, rng.uniform(30.0, 120.0) * KMH) for a, b in zip(edges[:-1], edges[1:])]
    cuts = np.sort(rng.uniform(0.0, end, 2 * int(rng.integers(0, 4))))
    gradients = [(a, b, rng.uniform(-0.02, 0.02)) for a, b in zip(cuts[0::2], cuts[1::2])]
    track = fastrail.Track(stations_m=stations, speed_limits=limits, gradients=gradients,
                           return_journey=False)
    return rng, track.sections


@pytest.mark.parametrize("seed", range(30))
def test_random_lines(seed):
    rng, sections = random_section_list(seed)
    for vehicle in (VT642, SIMPLE_REGEN):
        for section in sections:
            p_va = rng.uniform(0.3, 1.0)
            s_cr = rng.uniform(0.0, section.length_m)
            q = rng.uniform(0.5, 1.0)
            totals, _ = assert_twin_matches(vehicle, section, p_va, s_cr, q)
            assert totals.status == OK


@pytest.mark.parametrize("seed", range(12))
def test_random_lines_hybrid(seed):
    """Any x and starting SOC; without coasting (K1), charging with a lossless C1 (K2)."""
    rng, sections = random_section_list(100 + seed)
    for section in sections:
        x = rng.uniform(-1.0, 1.0)
        vehicle = HYBRID if x >= 0.0 else LOSSLESS_C1
        p_va, q, soc0 = rng.uniform(0.3, 1.0), rng.uniform(0.5, 1.0), rng.uniform(SOC_MIN, SOC_MAX)
        totals, _ = assert_twin_matches(vehicle, section, p_va, NO_COAST, q, x=x, soc0=soc0)
        assert totals.status == OK


# ---------------------------------------------------------------------------------------------
# regressions: kernel bugs K1-K4 found by the twin's author (fixed in the kernel)


COASTING = dict(section=MAINTALBAHN.sections[2], p_va=0.8, s_cr=0.5 * MAINTALBAHN.sections[2].length_m)


def test_twin_coasting_freely_decouples_the_mg():
    _, record = ref.simulate_reference(HYBRID, COASTING["section"], COASTING["p_va"], COASTING["s_cr"], x=0.5)
    free = (record["regime"] == COAST) & (record["braking_force_n"] == 0.0)
    assert free.sum() > 10
    assert np.all(record["mode"][free] == 5) and np.all(record["mg_power_w"][free] <= 0.0)


@pytest.mark.parametrize("x", [0.0, 0.5])  # 0.5: the battery empties, then the fuel differs too
def test_coasting_freely_agrees(x):
    assert_twin_matches(HYBRID, COASTING["section"], COASTING["p_va"], COASTING["s_cr"], x=x)


def test_twin_capped_charging_runs_the_engine_at_full_load():
    _, record = ref.simulate_reference(HYBRID, MAINTALBAHN.sections[0], 1.0, NO_COAST, x=-1.0, soc0=0.5)
    pt = hybrid_power_train(HYBRID)
    # steps that charge throughout (see test_engine_capacity_caps_charging: a step ending in a full-load
    # acceleration records that phase's point, up to a dt / (2 v) above full load)
    same_regime = np.append(record["regime"][1:] == record["regime"][:-1], True)
    charging = (record["mode"] == 4) & same_regime
    full_load = np.array([pt.full_load_torque(w) for w in record["engine_speed_rad_s"][charging]])
    assert np.isclose((record["engine_torque_nm"][charging] / full_load).max(), 1.0, rtol=1e-6)


def test_capped_charging_agrees():
    assert_twin_matches(HYBRID, MAINTALBAHN.sections[0], 1.0, NO_COAST, x=-1.0, soc0=0.5)


# a slight downhill at 80 km/h: cruising needs a little brake (~7 kW per unit at the gearbox input: more
# than the M/G's no-load loss in its best gear, less than the electrical auxiliaries at the SOC floor)
WEAK_BRAKING = one_section(6000.0, ((None, None, 80.0),), gradients=[(1000.0, 5000.0, -0.005)])


def test_twin_recuperation_at_the_soc_floor_takes_no_more_than_the_brake_gives():
    _, record = ref.simulate_reference(HYBRID, WEAK_BRAKING, 1.0, NO_COAST, x=0.0, soc0=SOC_MIN)
    pt = hybrid_power_train(HYBRID)
    idle_rate = pt.idle_fuel_rate_kg_s
    recuperating = np.flatnonzero(record["mode"] == 6)
    excess, kept = [], []
    for k in recuperating:
        demand = braking_demand(record, k)
        gear = pt.recuperation_gear(demand)
        if gear is None:
            continue  # a step of several phases: its means are not one phase's
        kept.append(k)
        brake_gives = pt.recuperation_braking_power_w(demand, gear, 0.0)
        excess.append(-record["mg_power_w"][k] / C2 - brake_gives)
    excess = np.array(excess)
    assert (excess > 1e3).sum() > 50  # the auxiliaries need more than the brake gives
    # ... and there the engine supplies the difference: it burns more than idling
    assert np.all(record["fuel_rate"][np.array(kept)[excess > 1e3]] > idle_rate * (1 + 1e-3))


def test_recuperation_at_the_soc_floor_agrees():
    assert_twin_matches(HYBRID, WEAK_BRAKING, 1.0, NO_COAST, x=0.0, soc0=SOC_MIN)


# with this clutch efficiency (p / c2) * c2 > p for some shaft powers p of the departure
C2_097 = with_mg(HYBRID, clutch_mg_efficiency=0.97)


def test_twin_pure_mg_drive_idles_the_engine():
    _, record = ref.simulate_reference(C2_097, MAINTALBAHN.sections[0], 1.0, NO_COAST, x=1.0)
    pt = hybrid_power_train(C2_097)
    departure = slice(0, 12)  # the battery is far from its limits, the M/G within its own
    assert np.all(record["mode"][departure] == 2)
    assert np.all(record["engine_speed_rad_s"][departure] == pt.idle_speed_rad_s)


def test_pure_mg_drive_agrees():
    assert_twin_matches(C2_097, MAINTALBAHN.sections[0], 1.0, NO_COAST, x=1.0)


# ---------------------------------------------------------------------------------------------
# regressions: two kernel bugs the twin's author found (now fixed in kernel and twin)


# a low comfort limit and a steep climb entered while cruising: a_traction < -a_max
STEEP_CLIMB = dict(vehicle=VT642.replace(accel_max_m_s2=0.3),
                   section=one_section(8000.0, gradients=[(3000.0, 6000.0, 0.06)]))


def test_steep_climb_with_a_low_comfort_limit_agrees():
    assert_twin_matches(STEEP_CLIMB["vehicle"], STEEP_CLIMB["section"], 1.0, NO_COAST)


def test_cruise_never_exceeds_max_traction_on_a_steep_climb():
    vehicle, section = STEEP_CLIMB["vehicle"], STEEP_CLIMB["section"]
    _, rec = kernel_simulate(vehicle, section, 1.0, NO_COAST, 1.0, max_steps_for(section))
    pt = ref.train_model(vehicle).powertrain
    gear, v = rec[L.REC_GEAR].astype(int) - 1, rec[L.REC_V]
    f_max = np.array([pt.max_traction_force_n(g, speed) for g, speed in zip(gear, v)])
    assert np.all(rec[L.REC_F_TRAC] <= f_max * (1 + 1e-9))


# the state one step before the stop of a run found by scanning s_cr: 0.17 m to go at 0.96 m/s,
# coasting at -2 m/s^2 (a heavy Davis A) with b = 3 m/s^2
CRAWL = dict(s=1999.8267892256367, v=0.9646641136371763, a=-2.0, b=3.0, x=2000.0, v_t=0.0)


def crawl_vehicle():
    # the heaviest rolling resistance a vehicle may have (5 % of its weight: coasting at -0.49
    # m/s^2) against a gentle 0.6 m/s^2 brake: coasting ends close to the braking curve
    return fastrail.SimpleVehicle(mass_kg=80000.0, rot_factor=1.0, force_max_n=400e3, power_max_w=4e6,
                                  brake_decel_m_s2=0.6, davis_a_n=39000.0, davis_b_n_s_m=0.0,
                                  davis_c_n_s2_m2=0.0, efficiency=0.9)


def test_overrun_status_agrees():
    section = one_section(2000.0, ((None, None, 72.0),))
    totals, _ = assert_twin_matches(crawl_vehicle(), section, 1.0, 1801.805, max_steps=2000)
    assert totals.status == OK


def test_curve_crossing_found_when_the_speed_reaches_zero_in_the_phase():
    c = CRAWL
    # exact crossing: gap0 = (a + b)(a t^2 + 2 v t), smallest root (the train is below the curve)
    gap0 = 2.0 * c["b"] * (c["x"] - c["s"]) + c["v_t"] ** 2 - c["v"] ** 2
    a, v = c["a"], c["v"]
    t_exact = (-v + math.sqrt(v * v + a * gap0 / (a + c["b"]))) / a
    assert 0.0 < t_exact < v / -a < 1.0  # crossed before the standstill, inside the phase
    tau = kernel_section._curve_crossing(c["s"], v, a, c["b"], c["x"], c["v_t"], 1.0)
    assert tau == pytest.approx(t_exact, rel=1e-9)
