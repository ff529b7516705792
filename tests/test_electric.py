"""Electric, battery-electric and diesel-electric vehicles; start and end speeds; kernel == twin.

Every run passes the physics invariants of ``invariants.py`` (with ``check_electric``: energy
balance at the supply, electric brake within its caps, SOC window).
"""

import math

import numpy as np
import pytest

import fastrail
from conftest import line
from electric_cases import battery, battery_electric, diesel_electric, electric_vehicle
from fastrail.testing import twin as ref
from fastrail.kernels.codes import BRAKE, OK
from fastrail.vehicles.electric import genset_max_power_w
from fastrail.errors import FastrailError, InfeasibleError
from fastrail.kernels import layout as L
from fastrail.kernels import section as kernel_section
from fastrail.kernels.pack import genset_tables, max_steps_for, pack_section, pack_vehicle
from fastrail.results import BATTERY_FIELDS, ELECTRIC_FIELDS, TRAJECTORY_FIELDS
from fastrail.track import KMH
from invariants import check_section

RTOL = 1e-9
ATOL = 1e-6  # [W, A, N] step means that pass through zero keep ~1e-10 absolute rounding

MAINTALBAHN = fastrail.load_track("maintalbahn")
GRADED = fastrail.Track(
    stations_m=[0.0, 4000.0, 9000.0],
    speed_limits=[(0.0, 1500.0, 100 * KMH), (1500.0, 2500.0, 60 * KMH), (2500.0, 9000.0, 110 * KMH)],
    gradients=[(500.0, 2000.0, 0.012), (2500.0, 3500.0, -0.025), (5000.0, 8000.0, 0.02)],
    dwell_s=[0.0, 30.0, 0.0], return_journey=True)
BENCH = fastrail.Track(stations_m=[0.0, 3000.0], speed_limits=[(0.0, 3000.0, 80 * KMH)], return_journey=False,
                       v_start_m_s=1.0, v_end_m_s=1.0)

# departing at the limit on a steep downhill: braking from the first step, with a full battery
DOWNHILL = fastrail.Track(stations_m=[0.0, 2500.0], speed_limits=[(0.0, 2500.0, 60 * KMH)],
                          gradients=[(0.0, 2500.0, -0.03)], return_journey=False, v_start_m_s=60 * KMH,
                          v_end_m_s=60 * KMH)

EV = electric_vehicle()
# all braking electric; b = min(120 kN, 2 MW / 44 m/s) / (k1 m) = 0.43 m/s^2. (A much weaker brake
# meets a planner limit the simple vehicle shares: on GRADED's last run the time jumps in s_cr.)
EV_NO_FRICTION = electric_vehicle(friction_brake=False, regen_force_max_n=120e3, regen_power_max_w=2.0e6)
EV_WEAK_BRAKE = electric_vehicle(friction_brake=False, regen_power_max_w=0.6e6)  # b = 0.13 m/s^2
EV_UNCAPPED = electric_vehicle(regen_force_max_n=None, regen_power_max_w=None)
BEV = battery_electric()
# charging limited hard (40 kW at the terminals) and starting at the top of the window: the battery's
# charge limits cut regeneration, the friction brake takes the rest
BEV_FULL = battery_electric(power_charge_max_w=40e3, soc_start=0.95)
DE = diesel_electric()
ALL = [EV, EV_NO_FRICTION, EV_UNCAPPED, BEV, BEV_FULL, DE]
IDS = ["ev", "ev-no-friction", "ev-uncapped", "bev", "bev-charge-limited", "diesel-electric"]


def kernel_run(vehicle, section, p_va, s_cr, q=1.0, soc0=0.5):
    n = max_steps_for(section)
    rec = np.zeros((L.NREC, n))
    totals = kernel_section.simulate(pack_vehicle(vehicle), pack_section(section), section.length_m, p_va, s_cr, q,
                                     0.0, soc0, n, rec)
    return totals, rec[:, :totals.steps]


def assert_twin(vehicle, section, p_va, s_cr, q=1.0):
    soc0 = vehicle.battery.soc_start if vehicle.kind == "battery-electric" else 0.5
    k, rec = kernel_run(vehicle, section, p_va, s_cr, q, soc0)
    t, record = ref.simulate_reference(vehicle, section, p_va, s_cr, q, None, 0.0, soc0)
    assert (k.status, k.steps) == (t.status, t.steps)
    np.testing.assert_allclose(t, k, rtol=RTOL, atol=1e-9)
    fields = {**TRAJECTORY_FIELDS, **ELECTRIC_FIELDS}
    if vehicle.kind == "battery-electric":
        fields.update(BATTERY_FIELDS)
    assert sorted(record) == sorted(fields)
    for name, (row, _) in fields.items():
        np.testing.assert_allclose(record[name], rec[row], rtol=RTOL, atol=ATOL, err_msg=name)
    return k, record


@pytest.mark.parametrize("vehicle", ALL, ids=IDS)
@pytest.mark.parametrize("track,index", [(MAINTALBAHN, 0), (MAINTALBAHN, 2), (GRADED, 0), (GRADED, 3), (BENCH, 0),
                                         (DOWNHILL, 0)])
@pytest.mark.parametrize("p_va,s_cr_share", [(1.0, None), (0.7, 0.4), (0.45, 0.0)])
def test_kernel_equals_twin(vehicle, track, index, p_va, s_cr_share):
    sec = track.sections[index]
    s_cr = kernel_section.NO_COAST if s_cr_share is None else s_cr_share * sec.length_m
    k, _ = assert_twin(vehicle, sec, p_va, s_cr)
    assert k.status == OK


def test_twin_cases_exercise_the_limits():
    """The cases above reach the electric brake's caps and the battery's charge limit."""
    sec = MAINTALBAHN.sections[2]
    _, rec = assert_twin(EV, sec, 1.0, kernel_section.NO_COAST)
    braking = rec["braking_force_n"] > 0
    assert np.any(rec["electric_brake_force_n"][braking] < rec["braking_force_n"][braking] * 0.999)  # capped
    _, rec = assert_twin(BEV_FULL, DOWNHILL.sections[0], 1.0, kernel_section.NO_COAST)
    # full battery: it takes nothing beyond the auxiliaries' draw, the friction brake the rest
    assert rec["soc"][0] == BEV_FULL.battery.soc_max
    assert rec["battery_power_w"][0] == pytest.approx(0.0, abs=1e-6)
    assert rec["electric_brake_force_n"][0] < 0.9 * rec["braking_force_n"][0]
    _, rec = assert_twin(DE, sec, 1.0, kernel_section.NO_COAST)
    assert rec["engine_speed_rad_s"].max() > rec["engine_speed_rad_s"].min()  # the set follows the load


@pytest.mark.parametrize("vehicle", ALL, ids=IDS)
def test_invariants_of_optimised_journeys(vehicle):
    res = fastrail.optimise(vehicle, GRADED, reserve=0.1, n_jobs=1, method="paper")
    for sec, s in zip(GRADED.sections, res.sections):
        check_section(vehicle, sec, s, target=s.target_time_s)
    fast = fastrail.time_optimal(vehicle, GRADED, method="paper")
    for sec, s in zip(GRADED.sections, fast.sections):
        check_section(vehicle, sec, s)
    assert res.time_s > fast.time_s


def test_results_split_energy_into_traction_regen_and_aux():
    res = fastrail.optimise(EV, MAINTALBAHN, reserve=0.1, n_jobs=2, method="paper")
    # energy at the pantograph = traction / efficiency + auxiliaries - regeneration (running and standing)
    assert res.energy_kwh == pytest.approx(res.traction_kwh + res.aux_kwh - res.regen_kwh, rel=1e-9)
    assert 0.0 < res.regen_kwh < res.traction_kwh
    assert res.fuel_l is None
    s = res.sections[0]
    assert s.energy_kwh == pytest.approx(s.traction_kwh + s.aux_kwh - s.regen_kwh, rel=1e-9)


def test_electric_brake_never_above_its_caps_per_step():
    sec = MAINTALBAHN.sections[2]
    for veh in (EV, EV_WEAK_BRAKE):
        res = fastrail.evaluate_section(veh, MAINTALBAHN, 2, 1.0, method="paper")
        tr = res.trajectory
        check_section(veh, sec, res)
        moving = tr.dt_s > 0
        power = tr.electric_brake_force_n[moving] * tr.ds_m[moving] / tr.dt_s[moving]
        assert power.max() <= veh.regen_power_max_w * (1 + 1e-9)
        assert tr.electric_brake_force_n.max() <= veh.regen_force_max_n * (1 + 1e-9)
        # the power cap binds somewhere (a real test of it): at the cap, a step's mean power is
        # P_cap x mean speed / highest speed, ~0.98 P_cap for a 1 s step braking at 0.9 m/s^2 from 25 m/s
        if veh.friction_brake:
            assert power.max() >= 0.97 * veh.regen_power_max_w
        else:  # the planner's b keeps within the caps: the electric brake does all the braking
            assert res.friction_brake_kwh == pytest.approx(0.0, abs=1e-9 * res.braking_energy_wheel_kwh)


def test_braking_power_cap_without_friction_brake():
    """Benchmark case: all braking electric within a power cap. The planner brakes at the
    deceleration the cap gives at the highest speed it runs (v_max or the line's highest limit), so
    on a level line every braking step is electric."""
    top = max(sec.max_limit_m_s for sec in BENCH.sections)
    veh = EV_WEAK_BRAKE.on_line(top)
    b = veh.planner_brake_decel_m_s2
    v_top = min(veh.speed_max_m_s, top)
    assert b == pytest.approx(min(veh.brake_decel_m_s2, min(veh.regen_force_max_n, veh.regen_power_max_w
                                                                / v_top) / (veh.rot_factor * veh.mass_kg)))
    assert b < veh.brake_decel_m_s2
    res = fastrail.optimise(veh, BENCH, reserve=0.1, n_jobs=1, method="paper")
    s = res.sections[0]
    check_section(veh, BENCH.sections[0], s, target=s.target_time_s)
    # resistance helps braking, so the electric brake takes all of it (to rounding)
    assert s.friction_brake_kwh == pytest.approx(0.0, abs=1e-9 * s.braking_energy_wheel_kwh + 1e-12)
    assert np.all(s.trajectory.a_m_s2 >= -b * (1 + 1e-6) - 1e-9)


@pytest.mark.parametrize("vehicle", [EV, DE, fastrail.load_vehicle("vt642")], ids=["ev", "de", "vt642"])
def test_nonzero_start_and_end_speeds(vehicle):
    """Benchmark lines: depart at 1 m/s, arrive at the station at 1 m/s; time- and fuel-optimal."""
    sec = BENCH.sections[0]
    for res in (fastrail.time_optimal(vehicle, BENCH, method="paper"), fastrail.optimise(vehicle, BENCH, reserve=0.15, n_jobs=1, method="paper")):
        s = res.sections[0]
        tr = s.trajectory
        assert tr.v_m_s[0] == 1.0
        assert tr.s_end_m == pytest.approx(sec.length_m, abs=1e-6)
        v_arrival = tr.v_m_s[-1] + tr.a_m_s2[-1] * tr.dt_s[-1]
        assert v_arrival == pytest.approx(1.0, abs=1e-6)
        check_section(vehicle, sec, s, target=None if res.kind == "time-optimal" else s.target_time_s)


def test_arrival_speed_reached_without_braking():
    """A run crawling at 1 m/s or coasting in at the arrival speed ends on the station's position."""
    trk = fastrail.Track(stations_m=[0.0, 800.0], speed_limits=[(0.0, 800.0, 40 * KMH)], return_journey=False,
                         v_end_m_s=2.0)
    k, rec = assert_twin(EV, trk.sections[0], 0.06, 0.0)  # v_d = 2.6 m/s, coast at once
    assert k.status == OK and k.s_end_m == 800.0
    assert BRAKE not in set(rec["regime"])  # never braked: the position ended the run


def test_battery_electric_soc_carried_and_reset_at_the_termini():
    res = fastrail.optimise(BEV, GRADED, reserve=0.1, n_jobs=1, method="paper")
    secs = res.sections
    assert secs[0].soc_start == BEV.battery.soc_start
    assert secs[2].soc_start == BEV.battery.soc_start  # charged at the terminus before the way back
    # carried through the dwell of 30 s at the middle station (auxiliaries from the battery)
    assert secs[1].soc_start < secs[0].soc_end
    drain = BEV.aux_power_w * 30.0 / BEV.battery.ocv(secs[0].soc_end) / BEV.battery.capacity_as
    assert secs[0].soc_end - secs[1].soc_start == pytest.approx(drain, rel=1e-2)  # R I^2 at 60 kW: < 1 %
    for sec, s in zip(GRADED.sections, secs):
        check_section(BEV, sec, s, target=s.target_time_s)


def test_battery_trajectory_does_not_depend_on_soc():
    """The wheel power cap is what the battery gives at its floor: the SOC changes the cost (losses,
    the charge window near the top) but never the trajectory."""
    sec = MAINTALBAHN.sections[2]
    a, ra = kernel_run(BEV, sec, 0.8, 0.5 * sec.length_m, soc0=0.95)
    b, rb = kernel_run(BEV, sec, 0.8, 0.5 * sec.length_m, soc0=0.3)
    np.testing.assert_array_equal(ra[L.REC_V], rb[L.REC_V])
    np.testing.assert_array_equal(ra[L.REC_S], rb[L.REC_S])
    assert a.cost != b.cost  # the energy does depend on it


def test_battery_electric_infeasible_names_where_the_soc_hits_the_floor():
    small = battery_electric(capacity_wh=20e3)
    with pytest.raises(InfeasibleError, match=r"subsection \d+ .*SOC floor 0.1 at \d+ m from"):
        fastrail.optimise(small, MAINTALBAHN, reserve=0.1, n_jobs=2, method="paper")


def test_diesel_electric_fuel_table_is_the_least_fuel_engine_speed():
    e = DE.engine
    fuel, speed, inv_dx = genset_tables(e, DE.n_engines, DE.generator_efficiency)
    p_max = genset_max_power_w(e, DE.n_engines, DE.generator_efficiency)
    rpm = np.linspace(e.idle_speed_rpm, e.max_speed_rpm, 20001)
    w = rpm * 2 * math.pi / 60
    full = np.interp(rpm, e.full_load_speed_rpm, e.full_load_torque_nm) * w
    k_f = 1.0 / (e.indicated_efficiency * e.fuel_lhv_j_kg)
    fric = (e.fmep_const_pa + e.fmep_per_krpm_pa * rpm / 1000.0) * e.displacement_m3 * w / (4 * math.pi)
    for share in (0.0, 0.1, 0.37, 0.8, 1.0):
        p_el = share * p_max
        i = int(round(p_el * inv_dx))
        p_el = i / inv_dx
        p_e = (p_el / (DE.n_engines * DE.generator_efficiency) + e.aux_const_w) / (1 - e.aux_cooling_share)
        ok = full >= p_e * (1 - 1e-12)
        brute = DE.n_engines * k_f * (p_e + fric[ok]).min()
        # brute force on a 0.075 rpm grid: the table's speed is exact (bisection), the brute one within a step
        assert fuel[i] == pytest.approx(brute, rel=1e-5)
        assert speed[i] == pytest.approx(w[ok][np.argmin(fric[ok])], abs=2 * (w[1] - w[0]))


def test_diesel_electric_standing_burns_the_auxiliaries_fuel():
    res = fastrail.optimise(DE, GRADED, reserve=0.1, n_jobs=1, method="paper")
    fuel, _, inv_dx = genset_tables(DE.engine, DE.n_engines, DE.generator_efficiency)
    rate = np.interp(DE.aux_power_w, np.arange(fuel.size) / inv_dx, fuel)
    assert res.dwell_fuel_kg == pytest.approx(rate * GRADED.dwell_total_s(), rel=1e-12)
    assert GRADED.dwell_total_s() == 60.0  # 30 s at the middle station, forth and back
    assert res.fuel_l > 0 and res.fuel_density_kg_l == DE.fuel_density_kg_l


def test_optimise_braking_for_electric_vehicles():
    """Gentler braking lets the capped electric brake take more: never worse than q = 1."""
    q1 = fastrail.optimise(EV, GRADED, reserve=0.15, n_jobs=1, method="paper")
    qb = fastrail.optimise(EV, GRADED, reserve=0.15, n_jobs=1, optimise_braking=True, method="paper")
    assert qb.energy_kwh <= q1.energy_kwh * (1 + 1e-9)
    assert any(s.q < 1.0 for s in qb.sections)
    assert all(s.x == 0.0 for s in qb.sections)
    for sec, s in zip(GRADED.sections, qb.sections):
        check_section(EV, sec, s, target=s.target_time_s)
    with pytest.raises(FastrailError, match="optimise_braking"):
        fastrail.optimise(DE, GRADED, optimise_braking=True, method="paper")


def test_hdf5_round_trip_keeps_the_electric_fields(tmp_path):
    res = fastrail.optimise(BEV, GRADED, reserve=0.1, n_jobs=1, method="paper")
    path = tmp_path / "bev.h5"
    res.to_hdf5(path)
    back = fastrail.read_hdf5(path)
    assert back.energy_kwh == pytest.approx(res.energy_kwh, rel=1e-12)
    assert back.traction_kwh == pytest.approx(res.traction_kwh, rel=1e-12)
    assert back.regen_kwh == pytest.approx(res.regen_kwh, rel=1e-12)
    assert back.aux_kwh == pytest.approx(res.aux_kwh, rel=1e-12)
    for a, b in zip(res.sections, back.sections):
        assert b.electric_brake_work_j == a.electric_brake_work_j
        np.testing.assert_array_equal(a.trajectory.soc, b.trajectory.soc)
        np.testing.assert_array_equal(a.trajectory.supply_power_w, b.trajectory.supply_power_w)
        np.testing.assert_array_equal(a.trajectory.electric_brake_force_n, b.trajectory.electric_brake_force_n)


# --- bad input


@pytest.mark.parametrize("field,value", [("regen_force_max_n", 0.0), ("regen_force_max_n", -5.0),
                                         ("regen_power_max_w", 0.0), ("power_max_w", 0.0), ("force_max_n", 0.0)])
def test_caps_must_be_positive(field, value):
    with pytest.raises(FastrailError, match=field):
        electric_vehicle(**{field: value})


@pytest.mark.parametrize("field,value", [("efficiency", 0.0), ("efficiency", 1.01), ("regen_efficiency", 0.0),
                                         ("regen_efficiency", -0.1), ("regen_efficiency", 1.5)])
def test_efficiencies_in_0_1(field, value):
    with pytest.raises(FastrailError, match=rf"{field} = .* outside the allowed range"):
        electric_vehicle(**{field: value})


def test_other_efficiencies_checked():
    with pytest.raises(FastrailError, match="generator_efficiency"):
        diesel_electric(generator_efficiency=1.2)
    with pytest.raises(FastrailError, match="charging_efficiency"):
        fastrail.BatteryElectricVehicle(traction=EV, battery=battery(), charging_efficiency=0.0)


@pytest.mark.parametrize("changes,match", [
    (dict(v_start_m_s=-1.0), "v_start_m_s = -1 is outside"),
    (dict(v_end_m_s=-0.5), "v_end_m_s = -0.5 is outside"),
    (dict(v_start_m_s=30.0), "v_start_m_s = 30 exceeds the speed limit"),
    (dict(v_end_m_s=25.0), "v_end_m_s = 25 exceeds the speed limit"),
    (dict(v_end_m_s=1.0, return_journey=True), "return_journey"),
    (dict(v_end_m_s=1.0, stations_m=[0.0, 1000.0, 3000.0], dwell_s=20.0), "dwell_s must be 0"),
    (dict(v_end_m_s=1.0, stations_m=[0.0, 1000.0, 3000.0]), "must be equal"),
])
def test_start_and_end_speeds_checked(changes, match):
    kw = dict(stations_m=[0.0, 3000.0], speed_limits=[(0.0, 3000.0, 80 * KMH)], return_journey=False)
    kw.update(changes)
    kw["speed_limits"] = [(0.0, kw["stations_m"][-1], 80 * KMH)]
    with pytest.raises(FastrailError, match=match):
        fastrail.Track(**kw)


def test_friction_free_braking_needs_a_usable_electric_brake():
    with pytest.raises(FastrailError, match="friction_brake = false: the electric brake force cap"):
        electric_vehicle(friction_brake=False, regen_force_max_n=1e3)
    # the power cap is judged at the speeds the vehicle runs: the line's highest limit (issue 18)
    weak = electric_vehicle(friction_brake=False, regen_power_max_w=1e3)
    with pytest.raises(FastrailError, match=r"friction_brake = false: the electric brake gives only .* m/s \("):
        fastrail.optimise(weak, BENCH, n_jobs=1, method="paper")


def test_builtin_electric_vehicles_load():
    mireo = fastrail.load_vehicle("mireo-2")
    bemu = fastrail.load_vehicle("mireo-plus-b")
    assert isinstance(mireo, fastrail.ElectricVehicle)
    assert isinstance(bemu, fastrail.BatteryElectricVehicle)
    assert bemu.battery.soc_start == bemu.battery.soc_max


# --- optimal control with regeneration (level track, constant efficiency, full credit)


def _coast_to_brake_speed(res, veh, length):
    """Speed U where coasting meets the braking curve, solved inside the step it happens in."""
    tr = res.trajectory
    k = int(np.argmax(tr.regime == BRAKE)) - 1
    assert tr.regime[k] == fastrail.kernels.codes.COAST
    me = veh.rot_factor * veh.mass_kg
    s, v = tr.s_m[k], tr.v_m_s[k]
    a = -tr.resistance_force_n[k] / me
    b = veh.planner_brake_decel_m_s2
    c0 = 2 * b * (length - s) - v * v
    c1 = c0 / (a + b)
    tau = c1 / (v + math.sqrt(v * v + a * c1))
    assert 0.0 <= tau <= 1.0
    return v + a * tau


@pytest.mark.parametrize("rho", [0.3, 0.6])
def test_optimal_coast_to_brake_speed_with_regeneration(rho):
    """Albrecht, Howlett et al., "The key principles of optimal train control" (Transp. Res. B 94,
    2016), with partial cost recovery rho of the braking work: minimise W_trac - rho W_brake (here
    the pantograph energy W_trac / eta - eta_r W_brake, so rho = eta eta_r). The Hamiltonian in
    distance is constant; equating it on the hold at V (adjoint p = v, mu = -psi(V)) and at the
    coast-to-brake switch (p / v = rho) gives

        U [phi'(V) - rho R(U)] = psi(V),   psi(v) = v^2 R'(v), phi(v) = v R(v),

    which is the no-regeneration relation U = psi(V) / phi'(V) at rho = 0 and U = V at rho = 1.
    """
    eta = 0.85
    veh = electric_vehicle(efficiency=eta, regen_efficiency=rho / eta, regen_force_max_n=None, regen_power_max_w=None,
                           aux_power_w=0.0, power_max_w=2e6, speed_max_m_s=60.0, davis_a_n=1500.0,
                           davis_b_n_s_m=30.0, davis_c_n_s2_m2=5.0, mass_kg=80000.0, rot_factor=1.06,
                           force_max_n=90000.0, brake_decel_m_s2=0.8)
    length = 12000.0
    res = fastrail.optimise(veh, line(length, 250.0), reserve=0.10, n_jobs=1,
                            settings=fastrail.SearchSettings(p_tol=1e-6, method="paper")).sections[0]
    v_hold = res.p_va * veh.speed_max_m_s
    assert v_hold < 0.999 * veh.speed_max_m_s  # interior optimum
    assert np.sum(res.trajectory.regime == fastrail.kernels.codes.CRUISE) >= 20  # a real hold phase
    A, B, C = veh.davis_a_n, veh.davis_b_n_s_m, veh.davis_c_n_s2_m2

    def resist(v):
        return A + B * v + C * v * v

    psi = v_hold**2 * (B + 2 * C * v_hold)
    dphi = A + 2 * B * v_hold + 3 * C * v_hold**2
    u_theory = __import__("scipy.optimize", fromlist=["brentq"]).brentq(
        lambda u: u * (dphi - rho * resist(u)) - psi, 1e-3, v_hold)
    u_model = _coast_to_brake_speed(res, veh, length)
    # the same discretisation tolerance as the no-regeneration test (test_theory.py): 1 s steps
    # discretise hold and coast, and the optimum in p_va is flat
    assert u_model == pytest.approx(u_theory, rel=0.02)
    # and the regeneration moves U the way the theory says: above the no-regeneration speed
    assert u_theory > psi / dphi


def test_energy_falls_and_is_convex_in_the_reserve_with_regeneration():
    veh = electric_vehicle(regen_force_max_n=None, regen_power_max_w=None, aux_power_w=0.0)
    trk = fastrail.Track(stations_m=[0.0, 2500.0, 6000.0], speed_limits=[(0.0, 6000.0, 33.0)], return_journey=False)
    reserves = np.array([0.02, 0.05, 0.10, 0.15, 0.20, 0.30, 0.40])
    energy = np.array([fastrail.optimise(veh, trk, reserve=r, n_jobs=1, method="paper").energy_kwh for r in reserves])
    slopes = np.diff(energy) / np.diff(reserves)
    assert np.all(slopes < 0.0), energy
    assert np.all(np.diff(slopes) > 0.0), slopes
