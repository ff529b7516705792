"""Hybrid energy management: ECMS (kernel == twin, per-step optimality, limits) and the journey SOC balance."""

import numpy as np
import pytest

import fastrail
from fastrail import FastrailError
from fastrail.testing import twin as ref
from fastrail.kernels.codes import OK
from fastrail.studies.strategies import compare_strategies, format_comparison, soc_range
from fastrail.kernels import powertrain
from fastrail.kernels.section import NO_COAST, run
from fastrail.kernels.pack import max_steps_for, pack_section, pack_vehicle
from invariants import check_section
from test_hybrid import check_hybrid_section
from test_reference import HYBRID, LOSSLESS_C1, MAINTALBAHN, assert_twin_matches, with_battery, with_mg

ECMS = HYBRID.replace(strategy="ecms")
SOC_TOL = fastrail.SearchSettings().soc_tol


def test_twin_constants_are_the_kernels():
    assert ref.ECMS_TIE_BAND == powertrain.ECMS_TIE_BAND and ref.ECMS_TIE_EPS == powertrain.ECMS_TIE_EPS
    mg = pack_vehicle(ECMS).mg
    assert mg.strategy == 1 and pack_vehicle(HYBRID).mg.strategy == 0
    assert mg.ecms_s0_kg_j == pytest.approx(ref.train_model(ECMS).powertrain.ecms_s0_kg_j, rel=1e-15)


# x near 0 is where ECMS balances on the built-in line; +-0.5 saturate (charge / discharge at the limits)
@pytest.mark.parametrize("index, x, p_va, s_cr_share, soc0", [
    (0, 0.0, 1.0, 0.6, 0.55), (2, -0.06, 0.8, 0.6, 0.6), (4, 0.01, 1.0, 0.6, 0.55), (7, -0.5, 0.6, 0.6, 0.75),
    (12, 0.5, 0.9, 0.6, 0.4), (16, -0.065, 0.45, 0.6, 0.5), (21, 0.03, 1.0, 2.0, 0.45), (25, 1.0, 0.7, 2.0, 0.35),
])
def test_kernel_equals_twin(index, x, p_va, s_cr_share, soc0):
    sec = MAINTALBAHN.sections[index]
    totals, record = assert_twin_matches(ECMS, sec, p_va, min(s_cr_share * sec.length_m, NO_COAST), x=x, soc0=soc0)
    assert totals[0] == OK


@pytest.mark.parametrize("vehicle, x, soc0", [
    (with_mg(LOSSLESS_C1, torque_max_nm=500.0).replace(strategy="ecms"), -1.0, 0.55),  # M/G torque limit
    (with_mg(LOSSLESS_C1, power_max_w=60e3).replace(strategy="ecms"), 1.0, 0.55),  # M/G power limit
    (with_battery(HYBRID, power_discharge_max_w=80e3).replace(strategy="ecms"), 1.0, 0.55),
    (with_battery(HYBRID, current_charge_max_a=90.0).replace(strategy="ecms"), -1.0, 0.55),
    (ECMS, 1.0, 0.32),  # the SOC floor
    (ECMS, -1.0, 0.79),  # the SOC ceiling
], ids=["mg-torque", "mg-power", "discharge-power", "charge-current", "soc-floor", "soc-ceiling"])
def test_kernel_equals_twin_at_the_limits(vehicle, x, soc0):
    sec = MAINTALBAHN.sections[2]
    _, record = assert_twin_matches(vehicle, sec, 1.0, NO_COAST, x=x, soc0=soc0)
    bat, mg = vehicle.battery, vehicle.motor_generator
    assert np.all(record["soc"] >= bat.soc_min - 1e-12) and np.all(record["soc"] <= bat.soc_max + 1e-12)
    assert np.all(record["battery_power_w"] <= bat.power_discharge_max_w * (1 + 1e-9))
    assert np.all(record["battery_power_w"] >= -bat.power_charge_max_w * (1 + 1e-9))
    assert np.all(record["battery_current_a"] <= bat.current_discharge_max_a * (1 + 1e-9))
    assert np.all(record["battery_current_a"] >= -bat.current_charge_max_a * (1 + 1e-9))
    assert np.all(np.abs(record["mg_power_w"]) <= mg.power_max_w * (1 + 1e-9))
    # whole steps of traction with the engine turning with the M/G (step means mix no other phase)
    pulling = (record["mode"] >= 3) & (record["traction_force_n"] > 0.0) & (record["braking_force_n"] == 0.0)
    w = record["engine_speed_rad_s"][pulling]
    assert np.all(np.abs(record["mg_power_w"][pulling]) <= mg.torque_max_nm * w * (1 + 1e-9))


def step_cost(pt, cost, tau, s, ocv):
    """J of one unit [kg/s] of a traction phase: fuel rate + s U_oc I."""
    return cost.fuel / (pt.n_units * tau) + s * ocv * cost.electric.battery_current_a


@pytest.mark.parametrize("seed", range(4))
def test_ecms_never_worse_than_a_constant_split_on_its_step_cost(seed):
    """At random traction points, the ECMS phase's J <= J of the constant split for every x of a
    fine grid (both within the same limits). Tolerance: the time sharing at the pure-electric tie
    can cost at most a quarter of the tie band (ECMS_TIE_BAND idle flows), plus rounding."""
    rng = np.random.default_rng(seed)
    pt_e = ref.train_model(ECMS).powertrain
    pt_c = ref.train_model(HYBRID).powertrain
    bat = HYBRID.battery
    tol = 0.25 * ref.ECMS_TIE_BAND * pt_e.engine_fuel_rate_kg_s(pt_e.idle_speed_rad_s, pt_e.idle_shaft_power_w)
    grid = np.linspace(-1.0, 1.0, 401)
    checked = 0
    for _ in range(40):
        v = rng.uniform(1.0, 33.0)
        gear = pt_e.gear_from_rest(v, pt_e.upshift_part_rad_s)
        force = rng.uniform(0.02, 1.0) * pt_e.max_traction_force_n(gear, v)
        if force <= 0.0:
            continue
        tau = rng.uniform(0.05, 1.0)
        soc = rng.uniform(bat.soc_min, bat.soc_max)
        x_s = rng.uniform(-0.2, 0.2)  # s = s0 8^(-x): the range where ECMS mixes its choices
        s = pt_e.ecms_equivalence_kg_j(x_s)
        demand = ref.PhaseDemand(gear=gear, v_step_start_m_s=v, wheel_force_n=force, pulling=True,
                                 distance_m=v * tau, duration_s=tau)
        ocv = pt_e.battery.open_circuit_voltage(soc)
        j_ecms = step_cost(pt_e, pt_e.traction_phase(demand, soc, x_s), tau, s, ocv)
        j_grid = [step_cost(pt_c, pt_c.traction_phase(demand, soc, x), tau, s, ocv) for x in grid]
        assert j_ecms <= min(j_grid) + tol + 1e-12 * abs(min(j_grid))
        checked += 1
    assert checked >= 30


@pytest.mark.parametrize("index", [0, 4, 7, 13, 21])
def test_final_soc_falls_as_x_grows(index):
    """balance_soc's contract, verified on the built-in line: SOC_end non-increasing in x over its
    whole bracket [-1, 2] (x in (1, 2] recuperates only the share 2 - x: since the M/G recuperates in
    its best gear, some subsections end above the start even at the cheapest battery, x = 1)."""
    sec = MAINTALBAHN.sections[index]
    veh, psec = pack_vehicle(ECMS), pack_section(sec)
    socs = [run(veh, psec, sec.length_m, 0.8, 0.7 * sec.length_m, 1.0, x, 0.6, max_steps_for(sec)).soc_end
            for x in np.linspace(-1.0, 2.0, 301)]
    assert np.all(np.diff(socs) <= 1e-12)  # rounding only
    assert socs[0] > 0.6 > socs[-1]  # the balance lies inside the bracket


def check_electric_balance(vehicle, res):
    """Per step: battery terminal power = DC link + electrical auxiliaries (linear, so exact in step
    means); chemical power >= terminal power (the resistive loss); charge conservation over the run.
    (test_hybrid's loss balance from R * mean(I)^2 does not hold under ECMS: where a phase is time-
    shared between charging and pure electric, mean(I^2) > mean(I)^2.)"""
    tr, bat = res.trajectory, vehicle.battery
    aux = vehicle.aux_electric_share * vehicle.engine.aux_const_w
    np.testing.assert_allclose(tr.battery_power_w, tr.dc_power_w + aux, rtol=1e-9, atol=1e-6)
    assert np.all(tr.chemical_power_w >= tr.battery_power_w - 1e-6)
    assert np.all(tr.dc_power_w - tr.mg_electric_power_w >= -1e-6)  # the converter only loses
    assert np.sum(tr.battery_current_a * tr.dt_s) == pytest.approx((res.soc_start - res.soc_end) * bat.capacity_as,
                                                                   rel=1e-9, abs=1e-6)


@pytest.fixture(scope="module")
def compared():
    return compare_strategies(HYBRID, MAINTALBAHN, n_jobs=2, method="paper")


def test_every_combination_is_physical_and_balanced(compared):
    soc0 = HYBRID.battery.soc_start
    for (strategy, balance), j in compared.items():
        assert j.settings["strategy"] == strategy and j.settings["soc_balance"] == balance
        assert strategy in j.kind or (strategy, balance) == ("constant", "subsection")
        for sec, res in zip(MAINTALBAHN.sections, j.sections):
            check_section(HYBRID, sec, res, res.target_time_s)
            if balance == "subsection":
                assert abs(res.soc_end - res.soc_start) <= SOC_TOL
                if strategy == "constant":
                    check_hybrid_section(HYBRID, sec, res)
            check_electric_balance(HYBRID, res)
        if balance == "journey":
            # SOC carried: each subsection starts where the last ended; the journey ends where it began
            starts = [s.soc_start for s in j.sections]
            ends = [s.soc_end for s in j.sections]
            assert starts[0] == soc0 and np.allclose(starts[1:], ends[:-1], rtol=0, atol=1e-12)
            assert abs(ends[-1] - soc0) <= SOC_TOL
        lo, hi = soc_range(j)
        assert HYBRID.battery.soc_min - 1e-9 <= lo <= hi <= HYBRID.battery.soc_max + 1e-9


def test_fuel_order_on_the_builtin_line(compared):
    fuel = {k: j.fuel_l for k, j in compared.items()}
    # 0.01 l: the searches' own tolerances (p_va to 1e-4, SOC to 1e-5 of 6 kWh) move the total ~1e-3 l
    assert fuel[("ecms", "subsection")] <= fuel[("constant", "subsection")] + 0.01
    # no order between the journey and the per-subsection balance: one x (or s) for the whole journey is
    # not a superset of one per subsection, and where the SOC window binds (the M/G recuperating in its
    # best gear fills the battery on some subsections) the per-subsection choice can be the cheaper one;
    # both balance the SOC (test_every_combination_is_physical_and_balanced)
    table = format_comparison(compared)
    assert "ecms" in table and f"{fuel[('ecms', 'journey')]:.2f}" in table


def test_bad_input(vt642):
    with pytest.raises(FastrailError, match=r"strategy = 'greedy' is unknown; allowed: 'constant', 'ecms'"):
        fastrail.optimise(HYBRID, MAINTALBAHN, strategy="greedy", method="paper")
    with pytest.raises(FastrailError, match=r"soc_balance = 'day' is unknown; allowed: 'subsection', 'journey'"):
        fastrail.optimise(HYBRID, MAINTALBAHN, soc_balance="day", method="paper")
    with pytest.raises(FastrailError, match=r"energy management needs a hybrid vehicle"):
        fastrail.optimise(vt642, MAINTALBAHN, strategy="ecms", method="paper")
    with pytest.raises(FastrailError, match=r"energy management needs a hybrid vehicle"):
        fastrail.optimise(HYBRID.replace(mg_enabled=False), MAINTALBAHN, soc_balance="journey", method="paper")
    with pytest.raises(FastrailError, match=r"strategy = 'x' is unknown"):
        HYBRID.replace(strategy="x")
