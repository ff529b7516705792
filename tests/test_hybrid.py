"""The parallel hybrid: SOC balance, limits, electrical energy balance, recuperation, bad input."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import fastrail
from fastrail import FastrailError
from fastrail.vehicles.components import Battery, MotorGenerator
from fastrail.vehicles.hybrid import HybridVehicle
from fastrail.kernels.section import run
from fastrail.kernels.pack import max_steps_for, pack_section, pack_vehicle
from fastrail.vehicles.components import RPM
from invariants import check_section

SOC_TOL = 1e-4


@pytest.fixture(scope="module")
def hybrid():
    return fastrail.load_vehicle("vt642-hybrid")


@pytest.fixture(scope="module")
def hybrid1(hybrid, maintalbahn):
    return fastrail.optimise(hybrid, maintalbahn, reserve=0.10, n_jobs=2, method="paper")


@pytest.fixture(scope="module")
def hybrid2(hybrid, maintalbahn):
    return fastrail.optimise(hybrid, maintalbahn, reserve=0.10, n_jobs=2, optimise_braking=True, method="paper")


def recuperation_speeds(vehicle, v0, v_mean):
    """Gearbox input speeds the M/G may recuperate through at a step: the locked gears within the M/G's
    speed at the step-start speed ``v0``, each at the step's mean speed (the kernel's rule; it picks the
    one that recuperates the most)."""
    d = vehicle.diesel
    w_lock = pack_vehicle(vehicle).transmission.lockup_turbine_speed_rad_s
    kw = [d.axle_ratio * r / d.wheel_radius_m for r in d.gearbox.ratios]
    return [k * v_mean for g, k in enumerate(kw)
            if k * v0 <= vehicle.motor_generator.speed_max_rpm * RPM and (g > 0 or k * v0 >= w_lock)]


def check_hybrid_section(vehicle, section, res):
    """Electric-path invariants of one hybrid section (per propulsion unit)."""
    tr, mg, bat = res.trajectory, vehicle.motor_generator, vehicle.battery
    assert tr.is_hybrid
    dt = tr.dt_s
    # SOC balanced and inside its window, at every step start and at the end
    assert abs(res.soc_end - res.soc_start) <= SOC_TOL
    assert np.all(tr.soc >= bat.soc_min - 1e-9) and np.all(tr.soc <= bat.soc_max + 1e-9)
    assert bat.soc_min - 1e-9 <= res.soc_end <= bat.soc_max + 1e-9
    # charge conservation: the current integrates to the SOC change
    assert np.sum(tr.battery_current_a * dt) == pytest.approx((res.soc_start - res.soc_end) * bat.capacity_as,
                                                              rel=1e-9, abs=1e-6)
    # battery and M/G limits (step means stay within the limits that hold in every phase)
    assert np.all(tr.battery_power_w <= bat.power_discharge_max_w * (1 + 1e-9))
    assert np.all(tr.battery_power_w >= -bat.power_charge_max_w * (1 + 1e-9))
    assert np.all(tr.battery_current_a <= bat.current_discharge_max_a * (1 + 1e-9))
    assert np.all(tr.battery_current_a >= -bat.current_charge_max_a * (1 + 1e-9))
    assert np.all(np.abs(tr.mg_power_w) <= mg.power_max_w * (1 + 1e-9))
    # electrical energy balance: U_oc * I = M/G electrical + auxiliaries + converter + resistance losses
    chem = np.sum(tr.chemical_power_w * dt)
    aux = vehicle.aux_electric_share * vehicle.engine.aux_const_w * np.sum(dt)
    conv_loss = np.sum((tr.dc_power_w - tr.mg_electric_power_w) * dt)
    r_loss = np.sum(bat.resistance_ohm * tr.battery_current_a**2 * dt)
    assert np.all(tr.dc_power_w - tr.mg_electric_power_w >= -1e-6)  # the converter only loses
    throughput = np.sum(np.abs(tr.chemical_power_w) * dt)
    assert abs(chem - (np.sum(tr.mg_electric_power_w * dt) + aux + conv_loss + r_loss)) <= 0.005 * throughput
    # recuperation: only while braking, through a locked gear within the gearbox input torque limit
    rec = tr.mode == 6
    for k in np.flatnonzero(rec):
        v_mean = tr.v_m_s[k] + 0.5 * tr.a_m_s2[k] * dt[k]
        # some gear the M/G may brake through holds both limits (the kernel's is one of them)
        assert any(-tr.mg_power_w[k] / mg.clutch_mg_efficiency / w_in <= vehicle.gearbox.input_torque_max_nm
                   * (1 + 1e-6) and -tr.mg_power_w[k] <= mg.torque_max_nm * w_in * (1 + 1e-9)
                   for w_in in recuperation_speeds(vehicle, tr.v_m_s[k], v_mean)), k
        assert tr.braking_force_n[k] > 0.0
    # (a step that starts recuperating and ends pulling keeps one mean M/G power: braking-only steps here)
    assert np.all(tr.mg_power_w[rec & (tr.traction_force_n == 0.0)] <= 0.0)
    assert res.recuperated_kwh <= res.braking_energy_wheel_kwh
    assert set(np.unique(tr.mode)) <= {1, 2, 3, 4, 5, 6}


def test_hybrid_1_journey(hybrid, maintalbahn, hybrid1, optimised_journey):
    for sec, res, diesel in zip(maintalbahn.sections, hybrid1.sections, optimised_journey.sections):
        check_section(hybrid, sec, res, target=diesel.target_time_s)  # the diesel's running times
        check_hybrid_section(hybrid, sec, res)
        assert res.q == 1.0 and -1.0 <= res.x <= 1.0
    assert hybrid1.fuel_l < optimised_journey.fuel_l
    assert 0.0 < hybrid1.recuperated_fraction < 1.0


def test_hybrid_2_journey(hybrid, maintalbahn, hybrid1, hybrid2):
    for sec, res, h1 in zip(maintalbahn.sections, hybrid2.sections, hybrid1.sections):
        check_section(hybrid, sec, res, target=h1.target_time_s)
        check_hybrid_section(hybrid, sec, res)
        assert 0.0 < res.q <= 1.0
        assert res.fuel_kg <= h1.fuel_kg * (1 + 1e-6)  # q = 1 is a candidate of the outer search
    assert hybrid2.fuel_l < hybrid1.fuel_l
    # gentler braking recuperates a larger share (the paper's point), of more braking energy
    assert hybrid2.recuperated_fraction > hybrid1.recuperated_fraction


def test_hybrid_on_graded_line_and_evaluate_section(hybrid):
    from fastrail.track import KMH

    graded_line = fastrail.Track(
        stations_m=[0.0, 4000.0, 9000.0],
        speed_limits=[(0.0, 1500.0, 100 * KMH), (1500.0, 2500.0, 60 * KMH), (2500.0, 9000.0, 110 * KMH)],
        gradients=[(500.0, 2000.0, 0.008), (2500.0, 3500.0, -0.006), (5000.0, 8000.0, 0.005)])
    opt = fastrail.optimise(hybrid, graded_line, reserve=0.15, n_jobs=1, method="paper")
    for sec, res in zip(graded_line.sections, opt.sections):
        check_section(hybrid, sec, res, target=res.target_time_s)
        check_hybrid_section(hybrid, sec, res)
    one = fastrail.evaluate_section(hybrid, graded_line, 1, 0.6, x=0.3, method="paper")
    assert one.x == 0.3 and one.trajectory.is_hybrid
    check_section(hybrid, graded_line.sections[1], one)


def test_time_optimal_hybrid_is_purely_diesel_driven(hybrid, maintalbahn):
    fast = fastrail.time_optimal(hybrid, maintalbahn, method="paper")
    same = fastrail.time_optimal(hybrid.as_diesel(), maintalbahn, method="paper")
    assert fast.fuel_kg == same.fuel_kg and fast.time_s == same.time_s
    assert fast.recuperated_kwh == 0.0


def test_mg_disabled_reproduces_the_diesel_of_the_same_mass(hybrid, maintalbahn):
    off = fastrail.optimise(hybrid.replace(mg_enabled=False), maintalbahn, n_jobs=1, method="paper")
    # the hybrid runs the diesel's running times; give the heavier diesel the same ones
    diesel = fastrail.optimise(hybrid.as_diesel(), maintalbahn, n_jobs=1,
                               running_times_s=[s.target_time_s for s in off.sections], method="paper")
    assert [(s.p_va, s.s_cr_m, s.time_s, s.fuel_kg) for s in off.sections] == \
        [(s.p_va, s.s_cr_m, s.time_s, s.fuel_kg) for s in diesel.sections]
    assert off.fuel_kg == diesel.fuel_kg


@pytest.mark.parametrize("index", [0, 3, 5, 12])
def test_an_enabled_mg_with_nothing_to_do_costs_the_diesel_plus_3_t_exactly(hybrid, maintalbahn, index):
    """The M/G switched on but idle: no boosting (x = 0), every auxiliary mechanical, a full battery
    (recuperation can store nothing, the engine idles). Clutch C2 then stays open in traction (no
    no-load loss, mode 1), and C1 is the diesel's clutch C (one model): fuel, time and work equal the
    diesel's with the hybrid's mass bit for bit."""
    idle_mg = hybrid.replace(aux_electric_share=0.0)
    sec = maintalbahn.sections[index]
    ps, ms = pack_section(sec), max_steps_for(sec)
    h = run(pack_vehicle(idle_mg), ps, sec.length_m, 0.8, 0.6 * sec.length_m, 1.0, 0.0, hybrid.battery.soc_max, ms)
    d = run(pack_vehicle(hybrid.as_diesel()), ps, sec.length_m, 0.8, 0.6 * sec.length_m, 1.0, 0.0, 0.5, ms)
    # (the M/G generates just its losses into a full battery: recuperated energy is rounding)
    assert h.status == d.status == 0 and abs(h.recuperated_j) < 1e-6 and h.soc_end == hybrid.battery.soc_max
    assert (h.time_s, h.cost, h.traction_work_j, h.braking_work_j, h.steps) == \
        (d.time_s, d.cost, d.traction_work_j, d.braking_work_j, d.steps)


def test_diesel_ignores_the_hybrid_arguments(vt642, maintalbahn):
    sec = maintalbahn.sections[3]
    veh, ps, ms = pack_vehicle(vt642), pack_section(sec), max_steps_for(sec)
    a = run(veh, ps, sec.length_m, 0.7, 1000.0, 1.0, 0.0, 0.5, ms)
    b = run(veh, ps, sec.length_m, 0.7, 1000.0, 1.0, 0.8, 0.2, ms)
    assert a._replace(soc_end=None, recuperated_j=None) == b._replace(soc_end=None, recuperated_j=None)


def test_x_moves_soc_but_not_the_trajectory(hybrid, maintalbahn):
    sec = maintalbahn.sections[5]
    veh, ps, ms = pack_vehicle(hybrid), pack_section(sec), max_steps_for(sec)
    runs = [run(veh, ps, sec.length_m, 0.8, 0.6 * sec.length_m, 1.0, x, 0.7, ms) for x in (-1.0, -0.3, 0.0, 0.4, 1.0)]
    assert len({r.time_s for r in runs}) == 1 and len({r.traction_work_j for r in runs}) == 1
    socs = [r.soc_end for r in runs]
    assert all(a >= b for a, b in zip(socs, socs[1:]))  # more boosting, lower final SOC
    assert socs[0] > socs[-1]


def test_bad_hybrid_input(hybrid, maintalbahn):
    bat, mg = hybrid.battery, hybrid.motor_generator
    with pytest.raises(FastrailError, match="battery SOC window inverted: soc_min = 0.8 must be below soc_max = 0.3"):
        dataclasses.replace(bat, soc_min=0.8, soc_max=0.3)
    with pytest.raises(FastrailError, match=r"battery.soc_max = 1.2 is outside the allowed range \[0, 1\]"):
        dataclasses.replace(bat, soc_max=1.2)
    with pytest.raises(FastrailError, match=r"battery.capacity_wh = 0 is outside the allowed range \(0, 1e\+08\]"):
        dataclasses.replace(bat, capacity_wh=0.0)
    with pytest.raises(FastrailError, match=r"battery.soc_start = 0.9 is outside the allowed range \[0.3, 0.8\]"):
        dataclasses.replace(bat, soc_start=0.9)
    with pytest.raises(FastrailError, match=r"motor_generator.converter_efficiency = 1.1 is outside .*\[0.01, 1\]"):
        dataclasses.replace(mg, converter_efficiency=1.1)
    with pytest.raises(FastrailError, match=r"motor_generator.clutch_mg_efficiency = 0 is outside"):
        dataclasses.replace(mg, clutch_mg_efficiency=0.0)
    with pytest.raises(FastrailError, match=r"aux_electric_share = 1.5 is outside"):
        hybrid.replace(aux_electric_share=1.5)
    with pytest.raises(FastrailError, match=r"x = 2.5 is outside the allowed range \[-1, 2\]"):
        fastrail.evaluate_section(hybrid, maintalbahn, 0, 0.5, x=2.5, method="paper")  # (1, 2]: the recuperation cap
    with pytest.raises(FastrailError, match=r"q = 1.5 is outside the allowed range \(0, 1\]"):
        fastrail.evaluate_section(hybrid, maintalbahn, 0, 0.5, q=1.5, method="paper")
    with pytest.raises(FastrailError, match="optimise_braking needs a hybrid"):
        fastrail.optimise(fastrail.load_vehicle("vt642"), maintalbahn, optimise_braking=True, method="paper")


def test_where_pure_mg_drive_still_charges_the_hybrid_recuperates_less(hybrid, graded_line):
    """Issue 18: a battery so small that even pure M/G drive (x = 1) ends above the start, and a long
    descent that fills the battery more than the next climb can spend within the subsection, were
    refused ("cannot be balanced"); x in (1, 2] recuperates only the share 2 - x and balances them."""
    from conftest import line

    tiny = hybrid.replace(battery=dataclasses.replace(hybrid.battery, capacity_wh=150.0))
    tol = fastrail.SearchSettings().soc_tol
    for vehicle, track, reserve, index in ((tiny, line(4000.0, 100.0), 0.1, 0), (hybrid, graded_line, 0.15, 2)):
        s = fastrail.optimise(vehicle, track, reserve=reserve, n_jobs=1, method="paper").sections[index]
        assert 1.0 < s.x <= 2.0 and abs(s.soc_end - s.soc_start) <= tol


def test_hybrid_toml_round_trip(tmp_path, hybrid):
    path = tmp_path / "h.toml"
    src = (Path(fastrail.__file__).parent / "data" / "vt642-hybrid.toml").read_text().replace('diesel = "vt642"', 'diesel = "vt642"')
    path.write_text(src.replace("capacity_wh = 6000.0", "capacity_wh = 9000.0"))
    mine = fastrail.load_vehicle(path)
    assert isinstance(mine, HybridVehicle) and mine.battery.capacity_wh == 9000.0
    assert isinstance(mine.motor_generator, MotorGenerator) and isinstance(mine.battery, Battery)
    path.write_text(src.replace("[battery]", "[battery]\nvolume_l = 3"))
    with pytest.raises(FastrailError, match=r"unknown key\(s\) volume_l"):
        fastrail.load_vehicle(path)


def test_hybrid_hdf5_round_trip(tmp_path, hybrid1):
    path = tmp_path / "h1.h5"
    hybrid1.to_hdf5(path)
    back = fastrail.read_hdf5(path)
    assert back.recuperated_kwh == pytest.approx(hybrid1.recuperated_kwh, rel=1e-12)
    a, b = back.sections[3], hybrid1.sections[3]
    assert (a.x, a.q, a.soc_start, a.soc_end) == (b.x, b.q, b.soc_start, b.soc_end)
    np.testing.assert_array_equal(a.trajectory.soc, b.trajectory.soc)
    np.testing.assert_array_equal(a.trajectory.mode, b.trajectory.mode)
