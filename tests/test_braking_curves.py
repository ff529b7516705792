"""Braking curves from the real brake (issue 14, item 1): the ``braking="curve"`` method.

The curves (``kernels.braking``) are integrated backward from every braking target from the brake's
force and power caps, q, resistance and gradient. Checked here: the constant-cap level-track case
is the paper's parabola (and runs as the paper's method), the deceleration along a curve is the
brake law's, limits and stops hold, timetables on steep gradients are met, the twin equals the
kernel, and the minimum running time of a regen-only intercity train matches an independent ODE
minimum-time integration (scipy), where the paper's constant deceleration is far above it.
"""

import math
import random

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fastrail
from fastrail.errors import FastrailError, InfeasibleError
from fastrail.kernels import layout as L
from fastrail.kernels.pack import max_steps_for, pack_vehicle
from fastrail.kernels.braking import LAW_STEP
from fastrail.kernels.pack_braking import HOLD_MARGIN, brake_law, held_section, packed_section
from fastrail.kernels.section import NO_COAST, run, simulate
from fastrail.results import BATTERY_FIELDS, ELECTRIC_FIELDS, HYBRID_FIELDS, TRAJECTORY_FIELDS
from fastrail.testing import twin
from fastrail.track import KMH
from fastrail.vehicles.components import GRAVITY_M_S2

from conftest import simple_vehicle
from electric_cases import electric_vehicle
from invariants import check_section
from test_feasible_timetables import electric as probe_electric

G_N = GRAVITY_M_S2  # the model's gravity (fastrail.vehicles.components)
SETTINGS = fastrail.SearchSettings(method="paper")
# a lossless simple vehicle: without resistance the constant-cap law is the paper's b exactly
FRICTIONLESS = simple_vehicle(davis_a_n=0.0, davis_b_n_s_m=0.0, davis_c_n_s2_m2=0.0)
# the intercity EMU of issue 14: all braking electric, 165 kN and 2.68 MW at the wheel -- 0.52 m/s^2
# at low speed, 0.19 m/s^2 at 160 km/h (the paper's planner brakes everywhere at the latter)
INTERCITY = electric_vehicle(mass_kg=300e3, rot_factor=1.06, force_max_n=250e3, power_max_w=4.0e6, efficiency=0.88,
                             regen_efficiency=0.85, regen_force_max_n=165e3, regen_power_max_w=2.68e6,
                             friction_brake=False, brake_decel_m_s2=0.9, davis_a_n=4000.0, davis_b_n_s_m=60.0,
                             davis_c_n_s2_m2=8.0, aux_power_w=150e3, speed_max_m_s=160 * KMH, name="intercity")
GRADED = fastrail.Track(stations_m=[0.0, 6000.0],
                        speed_limits=[(0, 3000, 120 * KMH), (3000, 4000, 80 * KMH), (4000, 6000, 120 * KMH)],
                        gradients=[(0, 2000, 0.01), (2000, 2950, -0.02), (2950, 5000, 0.0), (5000, 6000, 0.04)],
                        return_journey=False)


def curve_nodes(sec, j):
    """(positions [m], v^2 [m^2/s^2]) of target j's curve in a packed curve section."""
    w, off, n, law = sec[7], sec[8], sec[9], sec[10]
    start, count = int(off[j]), int(n[j])
    vals = w[start:start + count]
    keep = vals < 1e299
    x = sec[4][j] - law[LAW_STEP] * np.arange(count)
    return x[keep], vals[keep]


def test_constant_cap_on_level_track_is_the_paper_parabola():
    """Without resistance or gradient the law is the constant b: every node is v_t^2 + 2 b (x_t - s) to
    rounding (RK4 is exact for a constant right-hand side), and the runs equal the paper's to rounding
    (1e-9 relative: the tables sum ~1e4 roundings of 1e-16)."""
    track = fastrail.Track(stations_m=[0.0, 6000.0], speed_limits=[(0, 3000, 120 * KMH), (3000, 4000, 80 * KMH),
                                                                (4000, 6000, 120 * KMH)], return_journey=False)
    sec = track.sections[0]
    b = FRICTIONLESS.brake_decel_m_s2
    psec = packed_section(sec, FRICTIONLESS, "curve")
    for j in range(len(sec.target_x_m)):
        x, w = curve_nodes(psec, j)
        exact = sec.target_v_m_s[j] ** 2 + 2.0 * b * (sec.target_x_m[j] - x)
        assert np.allclose(w, exact, rtol=1e-12, atol=1e-9)
        assert x.size > 100  # the curve reaches up to the line's top speed
    paper = fastrail.time_optimal(FRICTIONLESS, track, method="paper")
    curve = fastrail.time_optimal(FRICTIONLESS, track, braking="curve", method="paper")
    assert curve.running_time_s == pytest.approx(paper.running_time_s, rel=1e-9)
    assert curve.energy_kwh == pytest.approx(paper.energy_kwh, rel=1e-9)
    opt_p = fastrail.optimise(FRICTIONLESS, track, reserve=0.1, n_jobs=1, method="paper")
    opt_c = fastrail.optimise(FRICTIONLESS, track, reserve=0.1, n_jobs=1, braking="curve", method="paper")
    assert opt_c.sections[0].time_s == pytest.approx(opt_p.sections[0].time_s, rel=1e-9)
    assert opt_c.energy_kwh == pytest.approx(opt_p.energy_kwh, rel=1e-9)


def test_power_capped_deceleration_is_the_brake_law():
    """Regen-only brake: each cell's deceleration (v^2 difference / 2 h) is the law
    (min(F_cap, P_cap / v) + R(v) + G) / (k1 m) at a speed within the cell: between its values at the
    cell's two node speeds (1e-12 slack for rounding)."""
    veh = INTERCITY.on_line(160 * KMH)
    a_cap, f_reg, p_cap = brake_law(veh)
    assert (a_cap, f_reg, p_cap) == (0.9, 165e3, 2.68e6)
    f_cap = min(a_cap * veh.rot_factor * veh.mass_kg, f_reg)
    track = fastrail.Track(stations_m=[0.0, 9000.0], speed_limits=[(0, 9000, 160 * KMH)],
                           gradients=[(0, 6000, 0.0), (6000, 9000, -0.01)], return_journey=False)
    sec = track.sections[0]
    psec = packed_section(sec, veh, "curve")
    x, w = curve_nodes(psec, 0)
    meff = veh.rot_factor * veh.mass_kg
    decel = (w[1:] - w[:-1]) / (2.0 * (x[:-1] - x[1:]))
    xm = 0.5 * (x[1:] + x[:-1])
    grade = np.where(xm > 6000.0, -0.01, 0.0)
    cos_g = 1.0 / np.sqrt(1.0 + grade**2)

    def law(v):
        return (np.minimum(f_cap, p_cap / np.maximum(v, 1e-12)) + veh.davis_a_n * cos_g + veh.davis_b_n_s_m * v
                + veh.davis_c_n_s2_m2 * v**2 + veh.mass_kg * G_N * grade * cos_g) / meff

    v0, v1 = np.sqrt(w[:-1]), np.sqrt(w[1:])
    lo, hi = law(v0), law(v1)
    top = np.maximum(lo, hi)
    # the law peaks where the power cap takes over from the force cap: that cell may reach the peak
    v_kink = p_cap / f_cap
    kink = (v0 < v_kink) & (v_kink < v1)
    top[kink] = np.maximum(top[kink], law(np.full(v0.shape, v_kink))[kink])
    inner = np.abs(xm - 6000.0) > 1.0  # the cell across the gradient change mixes both laws
    assert np.all(decel[inner] >= np.minimum(lo, hi)[inner] - 1e-12)
    assert np.all(decel[inner] <= top[inner] + 1e-12)
    assert kink.sum() == 1
    assert (v1 < v_kink).sum() > 100 and (v0 > v_kink).sum() > 100  # force-capped and power-capped cells
    assert np.sqrt(w[-2]) > 160 * KMH  # the curve reaches the line's top speed


def limit_at(sec, s):
    i = np.searchsorted(sec.limit_x_m, s, side="right") - 1
    return sec.limit_v_m_s[np.maximum(i, 0)]


@pytest.mark.parametrize("vehicle", [simple_vehicle(), INTERCITY], ids=["simple", "intercity"])
def test_limits_hold_and_the_train_stops_on_the_station(vehicle):
    for journey in (fastrail.time_optimal(vehicle, GRADED, braking="curve", method="paper"),
                    fastrail.optimise(vehicle, GRADED, reserve=0.1, n_jobs=1, braking="curve", method="paper")):
        sec, res = GRADED.sections[0], journey.sections[0]
        tr = res.trajectory
        assert np.all(tr.v_m_s <= limit_at(sec, tr.s_m) + 1e-6)
        # speeds inside each step too: the step's end is the next row's start; the arrival ends on the station
        assert tr.s_end_m == pytest.approx(sec.length_m, abs=1e-6)
        assert res.distance_m == pytest.approx(sec.length_m, abs=1e-6)


def test_the_weak_brake_on_a_climb_now_meets_its_timetable():
    """Issue 18's known remaining case (test_feasible_timetables' strict xfail): a 0.119 m/s^2 electric
    brake before a 1.53 % climb made the time jump in s_cr; with the curve including the gradient the
    same running time (103.42 s) is met, and so is the reserve-based one."""
    vehicle = probe_electric(False, 76_331, 50_000, 300_000)
    track = fastrail.Track(stations_m=[0, 400], speed_limits=[(0, 400, 110 * KMH)], gradients=[(0, 348, 0.0153)],
                           dwell_s=10.0, return_journey=False)
    with pytest.raises(InfeasibleError, match="jumps"):
        fastrail.optimise(vehicle, track, running_times_s=[103.42], n_jobs=1, method="paper")
    for kw in (dict(running_times_s=[103.42]), dict(reserve=0.196)):
        opt = fastrail.optimise(vehicle, track, n_jobs=1, braking="curve", method="paper", **kw)
        s = opt.sections[0]
        assert abs(s.time_s - s.target_time_s) <= SETTINGS.time_tol_s


@pytest.mark.parametrize("reserve", [0.05, 0.10, 0.20])
def test_a_line_ending_in_a_4_percent_climb_meets_its_target(reserve):
    track = fastrail.Track(stations_m=[0.0, 3000.0], speed_limits=[(0, 3000, 100 * KMH)],
                           gradients=[(2600, 3000, 0.04)], return_journey=False)
    vehicle = simple_vehicle(brake_decel_m_s2=0.35)
    opt = fastrail.optimise(vehicle, track, reserve=reserve, n_jobs=1, braking="curve", method="paper")
    s = opt.sections[0]
    assert abs(s.time_s - s.target_time_s) <= SETTINGS.time_tol_s
    # the curve brakes later on the climb (gravity helps): faster than the paper's minimum
    assert fastrail.time_optimal(vehicle, track, braking="curve", method="paper").running_time_s < \
        fastrail.time_optimal(vehicle, track, method="paper").running_time_s


def random_line(rng):
    n = rng.randint(1, 3)
    stations = np.cumsum([0.0] + [rng.uniform(1500.0, 5000.0) for _ in range(n)])
    end = float(stations[-1])
    cuts = sorted(rng.uniform(0.0, end) for _ in range(rng.randint(1, 6)))
    xs = [0.0, *cuts, end]
    gradients = [(xs[i], xs[i + 1], rng.uniform(-0.04, 0.04)) for i in range(len(xs) - 1)]
    lim_cuts = sorted(rng.uniform(0.0, end) for _ in range(rng.randint(0, 3)))
    lx = [0.0, *lim_cuts, end]
    limits = [(lx[i], lx[i + 1], rng.choice([60, 80, 100, 120]) * KMH) for i in range(len(lx) - 1)]
    return fastrail.Track(stations_m=list(stations), speed_limits=limits, gradients=gradients, return_journey=False)


@pytest.mark.parametrize("method", ["paper", "eco"])
@pytest.mark.parametrize("seed", range(6))
def test_fuzzed_steep_lines_meet_their_target_times(seed, method):
    """Gradients up to 4 % both ways, limit drops, reserves 5-20 %: every subsection within the search's
    time tolerance of its target, limits held, the train on the station -- for the paper's regime family
    on the braking curves and for the eco family."""
    rng = random.Random(seed)
    track = random_line(rng)
    vehicle = simple_vehicle() if seed % 2 == 0 else electric_vehicle()
    reserve = rng.uniform(0.05, 0.2)
    opt = fastrail.optimise(vehicle, track, reserve=reserve, n_jobs=1, braking="curve", method=method)
    for sec, s in zip(track.sections, opt.sections):
        assert abs(s.time_s - s.target_time_s) <= SETTINGS.time_tol_s, (seed, s.index, s.time_s, s.target_time_s)
        assert np.all(s.trajectory.v_m_s <= limit_at(sec, s.trajectory.s_m) + 1e-6)
        assert s.trajectory.s_end_m == pytest.approx(sec.length_m, abs=1e-6)


@pytest.mark.parametrize("vehicle", [simple_vehicle(), INTERCITY.on_line(120 * KMH), fastrail.load_vehicle("vt642")],
                         ids=["simple", "intercity", "vt642"])
def test_twin_equals_kernel(vehicle):
    sec = GRADED.sections[0]
    veh = pack_vehicle(vehicle)
    psec = packed_section(sec, vehicle, "curve")
    n = max_steps_for(sec)
    for p_va, s_cr in [(1.0, NO_COAST), (0.8, 2500.0), (0.9, 4500.0), (0.7, 1000.0)]:
        rec = np.zeros((L.NREC, n))
        r = simulate(veh, psec, sec.length_m, p_va, s_cr, 1.0, 0.0, 0.5, n, rec)
        ref, record = twin.simulate_reference(vehicle, sec, p_va, s_cr, braking="curve")
        assert r.status == ref.status == 0
        assert r.steps == ref.steps
        for name in ("time_s", "cost", "traction_work_j", "braking_work_j", "s_end_m", "recuperated_j"):
            assert getattr(r, name) == pytest.approx(getattr(ref, name), rel=1e-9, abs=1e-9), name
        # every row the twin records (the kernel fills the electric rows of every simple vehicle)
        for name, values in record.items():
            row = {**TRAJECTORY_FIELDS, **HYBRID_FIELDS, **ELECTRIC_FIELDS, **BATTERY_FIELDS}[name][0]
            np.testing.assert_allclose(values, rec[row, :r.steps], rtol=1e-9, atol=1e-9, err_msg=name)


# --- the regen-only intercity train against an independent minimum-time integration


def ode_minimum_time_s(vehicle, section, ds_m=0.5):
    """Minimum running time of ``section`` from the physics alone: v^2 over s from scipy's solve_ivp,
    forward at full traction min(F, P / v) held at the limits, backward from the stop at the brake
    law min(F_regen, P_regen / v) (resistance and gradient in both), clipped at the limits; the
    profile is the lower of the two, the time sum 2 ds / (v_i + v_i+1) (exact per constant-
    acceleration cell)."""
    meff = vehicle.rot_factor * vehicle.mass_kg
    m = vehicle.mass_kg
    length = float(section.length_m)
    lim_x, lim_v = np.asarray(section.limit_x_m), np.asarray(section.limit_v_m_s)
    grd_x, grd = np.asarray(section.grade_x_m), np.asarray(section.grade)
    cuts = np.unique(np.concatenate([lim_x, grd_x, [length]]))
    cuts = cuts[(cuts >= 0.0) & (cuts <= length)]
    grid = np.linspace(0.0, length, int(round(length / ds_m)) + 1)

    def piece(starts, values, s):
        return float(values[max(int(np.searchsorted(starts, s, side="right")) - 1, 0)])

    def resistance(v, g):
        return vehicle.davis_a_n / math.sqrt(1 + g * g) + vehicle.davis_b_n_s_m * v + vehicle.davis_c_n_s2_m2 * v * v

    def accel(v, g):
        f = min(vehicle.force_max_n, vehicle.power_max_w / max(v, 1e-9))
        return (f - resistance(v, g) - m * G_N * g / math.sqrt(1 + g * g)) / meff

    def decel(v, g):
        f = min(vehicle.brake_decel_m_s2 * meff, vehicle.regen_force_max_n, vehicle.regen_power_max_w / max(v, 1e-9))
        return (f + resistance(v, g) + m * G_N * g / math.sqrt(1 + g * g)) / meff

    def profile(rate, forward):
        """v^2 on the grid: integrated piece by piece in the direction of travel (forward) or against it."""
        out = np.empty_like(grid)
        w = 0.0
        pieces = list(zip(cuts[:-1], cuts[1:]))
        for x0, x1 in (pieces if forward else reversed(pieces)):
            mid = 0.5 * (x0 + x1)
            lim2, g = piece(lim_x, lim_v, mid) ** 2, piece(grd_x, grd, mid)
            w = min(w, lim2)
            a, b = (x0, x1) if forward else (x1, x0)
            sel = (grid >= x0) & (grid <= x1)
            pts = grid[sel] if forward else grid[sel][::-1]

            def rhs(_s, y, sign=1.0 if forward else -1.0):
                # v^2 grows by 2 rate per metre in the direction of integration, held at the limit
                r = 2.0 * rate(math.sqrt(max(y[0], 0.0)), g)
                return [sign * r if (y[0] < lim2 or r < 0.0) else 0.0]

            def at_limit(_s, y):
                return y[0] - lim2

            at_limit.terminal, at_limit.direction = True, 1
            vals = np.full(pts.size, lim2)
            start = a
            if w < lim2 * (1 - 1e-12):
                sol = solve_ivp(rhs, (a, b), [w], events=at_limit, dense_output=True, rtol=1e-11, atol=1e-9,
                                max_step=5.0)
                end = sol.t[-1]
                reach = (pts <= end) if forward else (pts >= end)
                vals[reach] = np.minimum(sol.sol(pts[reach])[0], lim2)
                start, w = end, min(float(sol.y[0, -1]), lim2)
            if (start != b) and rate(math.sqrt(lim2), g) < 0.0:
                sol = solve_ivp(rhs, (start, b), [w], dense_output=True, rtol=1e-11, atol=1e-9, max_step=5.0)
                rest = (pts >= start) if forward else (pts <= start)
                vals[rest] = sol.sol(pts[rest])[0]
                w = float(sol.y[0, -1])
            elif start != b:
                w = lim2
            out[sel] = vals if forward else vals[::-1]
        return out

    w = np.minimum(profile(accel, True), profile(decel, False))
    v = np.sqrt(np.maximum(w, 0.0))
    return float(np.sum(2.0 * np.diff(grid) / (v[1:] + v[:-1])))


INTERCITY_LINE = fastrail.Track(
    stations_m=[0.0, 14_000.0, 30_000.0, 48_000.0],
    speed_limits=[(0, 9_000, 160 * KMH), (9_000, 11_000, 100 * KMH), (11_000, 36_000, 160 * KMH),
                  (36_000, 40_000, 120 * KMH), (40_000, 48_000, 160 * KMH)],
    gradients=[(0, 5_000, 0.0), (5_000, 12_000, 0.008), (12_000, 22_000, -0.006), (22_000, 48_000, 0.0)],
    return_journey=False, name="intercity 48 km")


def test_regen_only_intercity_minimum_time_matches_the_ode():
    """Within 0.5 % of the ODE minimum (the kernel's 1 s explicit-Euler steps hold the resistance over a
    step); the paper's constant deceleration (0.19 m/s^2, the power cap at the top speed) is far above."""
    vehicle = INTERCITY.on_line(160 * KMH)
    oracle = sum(ode_minimum_time_s(vehicle, sec) for sec in INTERCITY_LINE.sections)
    curve = fastrail.time_optimal(INTERCITY, INTERCITY_LINE, braking="curve", method="paper").running_time_s
    paper = fastrail.time_optimal(INTERCITY, INTERCITY_LINE, method="paper").running_time_s
    assert abs(curve / oracle - 1.0) < 0.005, (curve, oracle)
    assert paper / oracle - 1.0 > 0.05, (paper, oracle)


# --- bad input


def test_a_target_below_the_curve_minimum_names_the_subsection_and_the_minimum():
    t_min = fastrail.time_optimal(INTERCITY, INTERCITY_LINE, braking="curve", method="paper").sections[1].time_s
    times = [1e4, t_min - 5.0, 1e4]
    with pytest.raises(InfeasibleError, match=r"subsection 1 .*below the minimum.*feasible range \[" +
                       f"{t_min:.2f}".replace(".", r"\.")):
        fastrail.optimise(INTERCITY, INTERCITY_LINE, running_times_s=times, n_jobs=1, braking="curve", method="paper")


def test_a_brake_that_cannot_hold_a_descent_is_an_error_naming_the_place():
    weak = electric_vehicle(friction_brake=False, regen_force_max_n=20e3, regen_power_max_w=0.3e6)
    track = fastrail.Track(stations_m=[0.0, 8000.0], speed_limits=[(0, 8000, 100 * KMH)],
                           gradients=[(2000, 7000, -0.04)], return_journey=False)
    with pytest.raises(FastrailError, match=r"cannot hold the train at .* -4\.00 % gradient at \d+ m from station 0"):
        fastrail.time_optimal(weak, track, braking="curve", method="paper")
    with pytest.raises(FastrailError, match="braking must be one of 'paper', 'curve'"):
        fastrail.time_optimal(weak, track, braking="parabola", method="paper")


# --- a descent the brake holds only below its limit

REGEN_ONLY = probe_electric(False, 70_000, 50_000, 300_000)  # 300 kW: 10.8 kN at 100 km/h, 50 kN below 21.6 km/h
HELD_LINE = fastrail.Track(stations_m=[0.0, 8000.0], speed_limits=[(0, 8000, 100 * KMH)],
                           gradients=[(2000, 6000, -0.025)], return_journey=True)


def held_speed_m_s(vehicle, grade):
    """Where P_cap / v + resistance balance the downhill force (bisection on the physics alone)."""
    cos_g = 1.0 / math.hypot(1.0, grade)

    def net(v):
        brake = min(vehicle.regen_force_max_n, vehicle.regen_power_max_w / max(v, 1e-12))
        res = vehicle.davis_a_n * cos_g + vehicle.davis_b_n_s_m * v + vehicle.davis_c_n_s2_m2 * v * v
        return brake + res + vehicle.mass_kg * G_N * grade * cos_g

    lo, hi = 0.0, 100 * KMH
    for _ in range(200):
        lo, hi = ((lo + hi) / 2, hi) if net((lo + hi) / 2) > 0 else (lo, (lo + hi) / 2)
    return lo


@pytest.mark.parametrize("method", ["paper", "eco"])
def test_a_descent_the_brake_holds_only_below_its_limit_is_run_at_that_speed(method):
    """At 100 km/h the 300 kW electric brake and the resistance leave the train speeding up down 2.5 %; at
    77 km/h they hold it. The planner runs the descent at that speed (a limit drop to it, its own
    braking target): the brakes never brake beyond the electric brake (before, the train held 100 km/h
    there with 12.9 kN of a friction brake it does not have), limits and stops hold, the kernel equals
    the twin, and the climb back is untouched."""
    down, up = HELD_LINE.sections
    v_held = held_speed_m_s(REGEN_ONLY, -0.025)
    assert 75 * KMH < v_held < 80 * KMH
    held = held_section(down, REGEN_ONLY)
    np.testing.assert_allclose(held.limit_x_m, [0.0, 2000.0, 6000.0])
    np.testing.assert_allclose(held.limit_v_m_s, [100 * KMH, v_held * (1 - HOLD_MARGIN), 100 * KMH], rtol=1e-9)
    np.testing.assert_allclose(held.target_x_m, [2000.0, 8000.0])
    assert held_section(up, REGEN_ONLY) is up
    for journey in (fastrail.time_optimal(REGEN_ONLY, HELD_LINE, method=method),
                    fastrail.optimise(REGEN_ONLY, HELD_LINE, reserve=0.1, n_jobs=1, method=method)):
        for sec, res in zip(HELD_LINE.sections, journey.sections):
            check_section(REGEN_ONLY, sec, res, curves=method == "eco")
        tr = journey.sections[0].trajectory
        on_descent = (tr.s_m >= 2000.0) & (tr.s_m <= 6000.0)
        assert tr.v_m_s[on_descent].max() <= v_held * (1 + 1e-9)
    braking = "curve" if method == "eco" else "paper"
    veh, n = pack_vehicle(REGEN_ONLY), max_steps_for(down)
    for p_va, s_cr in [(1.0, NO_COAST), (0.9, 4000.0)]:
        rec = np.zeros((L.NREC, n))
        r = simulate(veh, packed_section(down, REGEN_ONLY, braking), down.length_m, p_va, s_cr, 1.0, 0.0, 0.5, n, rec)
        ref, _ = twin.simulate_reference(REGEN_ONLY, down, p_va, s_cr, braking=braking)
        assert r.status == ref.status == 0 and r.steps == ref.steps
        for name in ("time_s", "cost", "braking_work_j", "s_end_m", "recuperated_j"):
            assert getattr(r, name) == pytest.approx(getattr(ref, name), rel=1e-9, abs=1e-9), name


def test_a_limit_drop_on_a_descent_the_brake_cannot_hold_at_the_drop_is_met():
    """Found by the feasible-timetable fuzz with the eco default: a 100 km/h limit from 1 m on a 400 m line
    down 2.2 %, where 300 kW cannot hold 100 km/h. The drop's braking curve was refused at once ("the
    brake cannot hold the train at 100.0 km/h"), though the train never gets near that speed there. Now
    both limits are the speed the brake holds (``held_section``), and a curve that meets a gradient the
    brake holds only more slowly falls backward toward that speed instead of failing."""
    track = fastrail.Track(stations_m=[0, 400], speed_limits=[(0, 1, 110 * KMH), (1, 400, 100 * KMH)],
                           gradients=[(0, 400, -0.022)], dwell_s=10.0, return_journey=False)
    for method in ("eco", "paper"):
        opt = fastrail.optimise(REGEN_ONLY, track, reserve=0.02, n_jobs=1, method=method)
        (sec,), (res,) = track.sections, opt.sections
        assert abs(res.time_s - res.target_time_s) <= SETTINGS.time_tol_s
        check_section(REGEN_ONLY, sec, res, target=res.target_time_s, curves=method == "eco")


@pytest.mark.parametrize("descent_end_m", [7100.0, 7120.0, 7150.0])
def test_braking_across_the_end_of_a_descent_stays_within_the_brake(descent_end_m):
    """Found by the long pipeline fuzz: braking along the stop's curve in a step that crosses the end of a
    3.125 % descent, the chord to the curve point at the step end averaged the descent's slope of the curve
    with the level's and asked 1.6 % more than the VT642's full brake on the descent part. The phase now
    ends on the curve where the gradient changes. Kernel and twin alike."""
    vehicle = fastrail.load_vehicle("vt642")
    track = fastrail.Track(stations_m=[0, 7200], speed_limits=[(0, 7200, 50 * KMH)],
                           gradients=[(2000, descent_end_m, -0.03125)], return_journey=False)
    (sec,) = track.sections
    for method, braking in (("eco", None), ("paper", "curve")):
        (res,) = fastrail.time_optimal(vehicle, track, method=method, braking=braking).sections
        check_section(vehicle, sec, res, curves=True)
    veh, n = pack_vehicle(vehicle), max_steps_for(sec)
    rec = np.zeros((L.NREC, n))
    r = simulate(veh, packed_section(sec, vehicle, "curve"), sec.length_m, 1.0, NO_COAST, 1.0, 0.0, 0.5, n, rec)
    ref, _ = twin.simulate_reference(vehicle, sec, 1.0, NO_COAST, braking="curve")
    assert r.status == ref.status == 0 and r.steps == ref.steps
    for name in ("time_s", "cost", "braking_work_j", "s_end_m"):
        assert getattr(r, name) == pytest.approx(getattr(ref, name), rel=1e-9, abs=1e-9), name


def test_the_curves_follow_q_and_the_vehicle():
    """The curves depend on q (Hybrid 2's search varies it inside compiled code) and on the vehicle's body:
    a run rebuilds them where its q or body differs from the build's, so every run equals one on a section
    packed for it, and the twin."""
    sec = GRADED.sections[0]
    light, heavy = simple_vehicle(), simple_vehicle(mass_kg=120000.0)
    n = max_steps_for(sec)
    shared = packed_section(sec, light, "curve", q=1.0)
    for vehicle, q in [(light, 0.7), (heavy, 0.7), (light, 1.0)]:
        own = packed_section(sec, vehicle, "curve", q=q)
        a = run(pack_vehicle(vehicle), shared, sec.length_m, 1.0, NO_COAST, q, 0.0, 0.5, n)
        b = run(pack_vehicle(vehicle), own, sec.length_m, 1.0, NO_COAST, q, 0.0, 0.5, n)
        assert a == b
        ref, _ = twin.simulate_reference(vehicle, sec, 1.0, NO_COAST, q, braking="curve")
        assert a.time_s == pytest.approx(ref.time_s, rel=1e-9) and a.cost == pytest.approx(ref.cost, rel=1e-9)
    gentler = run(pack_vehicle(light), shared, sec.length_m, 1.0, NO_COAST, 0.5, 0.0, 0.5, n)
    assert gentler.time_s > a.time_s  # half the brake force: braking starts earlier
