"""Issue 18: never refuse a feasible timetable.

Random real-shaped journeys (the distributions of ``bench/feasibility_probe.py``: 2-6 stops 0.4-6 km
apart, limits 40-120 km/h, gradients up to +-40 permille, reserves 2-30 %) over every vehicle kind:
every refusal is genuinely infeasible (an uphill too steep to start on, a running time below the
vehicle's own minimum or above the stated maximum, ``solve.journey.slowest_time``), every running
time is met to the search tolerance, every hybrid journey ends at its starting SOC -- with the paper's
method and with the eco default.

Profiles: ``FASTRAIL_FUZZ=ci`` (default, ~300 journeys per method) and ``FASTRAIL_FUZZ=long`` (~2 100).
"""

import dataclasses
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fastrail
from fastrail import InfeasibleError
from fastrail.kernels.codes import SEARCH_OK
from fastrail.kernels.pack import max_steps_for, pack_limits, pack_section, pack_vehicle
from fastrail.kernels.search import feasible_p_range, optimise_section
from fastrail.solve.journey import slowest_time
from fastrail.track import KMH
from conftest import simple_vehicle
from electric_cases import diesel_electric

LONG = os.environ.get("FASTRAIL_FUZZ") == "long"
S = fastrail.SearchSettings(method="paper")
TOL = S.time_tol_s * (1 + 1e-9)

VT642 = fastrail.load_vehicle("vt642")
HYBRID = fastrail.load_vehicle("vt642-hybrid")
MIREO = fastrail.load_vehicle("mireo-2")


def electric(friction_brake, mass_kg, regen_force_max_n, regen_power_max_w):
    """The probe's electric vehicles: mireo-2 at another mass, other electric-brake caps, the class
    default top speed 100 m/s."""
    fields = {f.name: getattr(MIREO, f.name) for f in dataclasses.fields(MIREO)}
    fields.update(mass_kg=mass_kg, regen_force_max_n=regen_force_max_n, regen_power_max_w=regen_power_max_w,
                  speed_max_m_s=100.0, friction_brake=friction_brake, davis_a_n=MIREO.davis_a_n * mass_kg / MIREO.mass_kg)
    return fastrail.ElectricVehicle(**fields)


@st.composite
def vehicles(draw, kind):
    if kind == "vt642":
        return VT642.replace(mass_kg=draw(st.integers(70_000, 90_000)))
    if kind == "vt642-hybrid":
        return HYBRID
    if kind == "simple":
        return simple_vehicle()
    if kind.startswith("electric-"):
        return electric(kind == "electric-friction", draw(st.integers(70_000, 100_000)),
                        draw(st.integers(50_000, 100_000)), draw(st.integers(300_000, 1_200_000)))
    if kind == "battery-electric":
        return fastrail.load_vehicle("mireo-plus-b")
    return diesel_electric()


def _cuts(draw, length):
    k = draw(st.integers(0, 4))
    return [0, *sorted(set(draw(st.lists(st.integers(1, length - 1), min_size=k, max_size=k)))), length]


@st.composite
def journeys(draw):
    """(track, reserve): the probe's line distributions (``random_line``) drawn by hypothesis."""
    n = draw(st.integers(2, 6))
    gaps = draw(st.lists(st.integers(400, 6000), min_size=n - 1, max_size=n - 1))
    stations = [0]
    for g in gaps:
        stations.append(stations[-1] + g)
    end = stations[-1]
    edges = _cuts(draw, end)
    limits = [(a, b, draw(st.sampled_from(range(40, 121, 10))) * KMH) for a, b in zip(edges[:-1], edges[1:])]
    edges = _cuts(draw, end)
    grads = []
    for a, b in zip(edges[:-1], edges[1:]):
        g = draw(st.one_of(st.just(0), st.integers(-400, 400))) / 10_000.0
        if g != 0.0:
            grads.append((a, b, g))
    track = fastrail.Track(stations_m=stations, speed_limits=limits, gradients=grads,
                           dwell_s=draw(st.integers(20, 80)) / 2.0, return_journey=draw(st.booleans()),
                           name="random")
    return track, draw(st.integers(20, 300)) / 1000.0


def legitimate_refusal(err, vehicle, track, reserve, method="paper"):
    """True if the refusal is genuinely infeasible (and says so)."""
    msg = str(err)
    if "too steep for the vehicle to start on" in msg:
        return True
    if "cannot be met: it is below the minimum (time-optimal) running time" in msg:
        # a hybrid runs its diesel's running times: its own minimum may be above them
        i = int(msg.split("subsection ")[1].split(" ")[0])
        own = fastrail.time_optimal(vehicle, track, method=method).sections[i].time_s
        diesel = fastrail.time_optimal(vehicle.timing_vehicle(), track, method=method).sections[i].time_s
        return diesel * (1.0 + reserve) < own and "feasible range [" in msg
    return False


def check_journey(vehicle, track, reserve, method="paper"):
    try:
        opt = fastrail.optimise(vehicle, track, reserve=reserve, n_jobs=1, method=method)
    except InfeasibleError as err:
        assert legitimate_refusal(err, vehicle, track, reserve, method), str(err)
        return
    for s in opt.sections:
        assert abs(s.time_s - s.target_time_s) <= TOL, (s.index, s.time_s, s.target_time_s)
    if vehicle.hybrid_active:
        start = vehicle.battery.soc_start
        deficits = {d[0] for d in opt.settings.get("soc_deficits", [])}
        for s in opt.sections:
            # balanced, or the deficit rule: carried from a subsection that cannot balance, recovered later
            assert (abs(s.soc_end - s.soc_start) <= S.soc_tol or s.index in deficits
                    or abs(s.soc_end - start) <= S.soc_tol), (s.index, s.soc_start, s.soc_end)
        assert abs(opt.sections[-1].soc_end - start) <= S.soc_tol or deficits


KINDS = {"vt642": 60, "vt642-hybrid": 20, "simple": 45, "electric-friction": 45, "electric-regen-only": 45,
         "battery-electric": 45, "diesel-electric": 45}  # 305 journeys per method in CI, x 7 in the long profile


@pytest.mark.parametrize("method", ["paper", "eco"])
@pytest.mark.parametrize("kind", list(KINDS))
def test_every_feasible_timetable_is_met(kind, method):
    n = KINDS[kind] * (7 if LONG else 1)

    @settings(max_examples=n, deadline=None, derandomize=not LONG, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(journey=journeys(), vehicle=vehicles(kind))
    def one(journey, vehicle):
        track, reserve = journey
        check_journey(vehicle, track, reserve, method)

    one()


@pytest.mark.parametrize("method", ["paper", "eco"])
def test_every_running_time_between_the_minimum_and_the_stated_maximum_is_met(method):
    """Timetables anywhere in [time-optimal, slowest_time] (the stated maximum) of every subsection, with
    the method's own minimum and maximum."""
    chosen = fastrail.SearchSettings(method=method)

    @settings(max_examples=60 if LONG else 12, deadline=None, derandomize=not LONG, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(journey=journeys(), kind=st.sampled_from(["vt642", "simple", "electric-friction", "diesel-electric"]),
           share=st.floats(0.0, 1.0))
    def one(journey, kind, share):
        track, _ = journey
        vehicle = {"vt642": VT642, "simple": simple_vehicle(),
                   "electric-friction": electric(True, 85_000, 80_000, 8e5), "diesel-electric": diesel_electric()}[kind]
        try:
            fastest = fastrail.time_optimal(vehicle, track, method=method)
        except InfeasibleError as err:
            assert "too steep for the vehicle to start on" in str(err)
            return
        times = []
        for sec, f in zip(track.sections, fastest.sections):
            slow = slowest_time(vehicle, sec, settings=chosen)
            times.append(f.time_s + share * (slow - f.time_s))
        opt = fastrail.optimise(vehicle, track, running_times_s=times, n_jobs=1, method=method)
        for s, t in zip(opt.sections, times):
            assert abs(s.time_s - t) <= TOL, (s.index, s.time_s, t)

    one()


def test_the_issue_case_is_optimised():
    """The issue's reproduction: VT642 at 87.6 t, 6 stations, return journey, reserve 18 %."""
    vehicle = fastrail.load_vehicle("vt642").replace(mass_kg=87624)
    track = fastrail.Track(
        stations_m=[0, 5806, 11202, 15988, 17005, 22998],
        speed_limits=[(a, b, v * KMH) for a, b, v in [(0, 388, 40), (388, 855, 60), (855, 3132, 40),
                                                       (3132, 22998, 80)]],
        gradients=[(a, b, g / 1000.0) for a, b, g in [(3805, 17569, 11.7), (17569, 18615, -3.7),
                                                      (18615, 22998, -14.9)]],
        dwell_s=16.5, return_journey=True)
    opt = fastrail.optimise(vehicle, track, reserve=0.18, n_jobs=1, method="paper")
    fastest = fastrail.time_optimal(vehicle, track, method="paper")
    assert len(opt.sections) == 10
    for s, f in zip(opt.sections, fastest.sections):
        assert abs(s.time_s - 1.18 * f.time_s) <= TOL
        assert s.fuel_kg < f.fuel_kg


def test_a_descent_where_the_cruise_end_has_no_authority():
    """The commonest case of the issue: 1911 m on a -2.6 % descent, 100 km/h: coasting holds v_d with
    the brake, so s_cr moves no time and the p_va range meeting the target is a point."""
    track = fastrail.Track(stations_m=[0, 1911], speed_limits=[(0, 1911, 100 * KMH)],
                           gradients=[(0, 37, -0.0373), (37, 1911, -0.0259)], return_journey=False)
    sec = track.sections[0]
    veh, ps, ms = pack_vehicle(VT642), pack_section(sec), max_steps_for(sec)
    lim = pack_limits(S, ms)
    target = 1.2 * fastrail.time_optimal(VT642, track, method="paper").sections[0].time_s
    pr = feasible_p_range(veh, ps, sec.length_m, 1.0, target, lim)
    assert pr.p_max - pr.p_min < S.p_tol  # the paper's search has nothing to search
    r = optimise_section(veh, ps, sec.length_m, 1.0, target, 0.5, False, lim)
    assert r.status == SEARCH_OK and abs(r.time_s - target) <= TOL


def test_infeasible_running_times_name_the_range_and_why():
    track = fastrail.Track(stations_m=[0, 3000], speed_limits=[(0, 3000, 100 * KMH)], return_journey=False)
    sec = track.sections[0]
    t_min = fastrail.time_optimal(VT642, track, method="paper").sections[0].time_s
    t_max = slowest_time(VT642, sec, settings=fastrail.SearchSettings(method="paper"))
    with pytest.raises(InfeasibleError, match=r"subsection 0 .*below the minimum running time .*feasible range \["):
        fastrail.optimise(VT642, track, running_times_s=[t_min - 1.0], n_jobs=1, method="paper")
    with pytest.raises(InfeasibleError, match=r"subsection 0 .*above the maximum running time .*feasible range \["):
        fastrail.optimise(VT642, track, running_times_s=[t_max + 1.0], n_jobs=1, method="paper")
    opt = fastrail.optimise(VT642, track, running_times_s=[t_max - 0.01], n_jobs=1, method="paper")
    assert abs(opt.sections[0].time_s - (t_max - 0.01)) <= TOL


def test_an_all_electric_brake_is_judged_at_the_line_speed():
    """Judged at the class default top speed 100 m/s, the electric brake's power cap gives 0.034 m/s^2
    and the vehicle was refused; it runs at most the line's 120 km/h, where it gives 3x as much."""
    weak = electric(False, 95_000, 60_000, 350_000)
    assert weak.brake_speed_m_s == 100.0
    track = fastrail.Track(stations_m=[0, 2500, 6000], speed_limits=[(0, 6000, 120 * KMH)],
                           gradients=[(1000, 2000, 0.02)], return_journey=False)
    opt = fastrail.optimise(weak, track, reserve=0.1, n_jobs=1, method="paper")
    on_line = weak.on_line(120 * KMH)
    assert on_line.planner_brake_decel_m_s2 > 2.5 * weak.planner_brake_decel_m_s2
    for s in opt.sections:
        assert abs(s.time_s - s.target_time_s) <= TOL
        assert s.trajectory.a_m_s2.min() >= -on_line.planner_brake_decel_m_s2 * (1 + 1e-6) - 1e-9 - 0.4  # gradients
    too_weak = electric(False, 95_000, 60_000, 20_000)
    with pytest.raises(fastrail.FastrailError, match=r"electric brake gives only .* at 33.3333 m/s \(the line's "
                                                     r"highest limit"):
        fastrail.optimise(too_weak, track, n_jobs=1, method="paper")


def test_a_hybrid_balances_on_a_long_descent_and_carries_a_climb():
    """Down a long descent even pure M/G drive (x = 1) charges: x in (1, 2] recuperates less. Up a long
    climb even x = -1 drains: the deficit is carried and recovered on the way back. (5 %: since
    issue 13 -- C2 open when the M/G idles, the engine point at the mean speed -- the engine has the
    spare power to balance 4.5 %; measured SOC 0.70 -> 0.61 up 5 %.)"""
    track = fastrail.Track(stations_m=[0, 8000], speed_limits=[(0, 8000, 100 * KMH)],
                           gradients=[(500, 7500, 0.05)], return_journey=True)
    opt = fastrail.optimise(HYBRID, track, reserve=0.1, n_jobs=1, method="paper")
    up, down = opt.sections
    assert opt.settings["soc_deficits"] and opt.settings["soc_deficits"][0][0] == 0
    assert up.soc_end < up.soc_start and up.x == -1.0
    assert abs(down.soc_end - HYBRID.battery.soc_start) <= S.soc_tol
    for s in opt.sections:
        assert abs(s.time_s - s.target_time_s) <= TOL
    descent = fastrail.Track(stations_m=[0, 8000], speed_limits=[(0, 8000, 100 * KMH)],
                             gradients=[(500, 7500, -0.03)], return_journey=False)
    (s,) = fastrail.optimise(HYBRID, descent, reserve=0.1, n_jobs=1, method="paper").sections
    assert s.x > 1.0 and abs(s.soc_end - s.soc_start) <= S.soc_tol


@pytest.mark.xfail(strict=True, reason="remaining (issue 18): the step's time jumps in s_cr where the braking curve "
                   "meets a climb steeper than b's deceleration (found by the long profile)")
def test_a_weak_all_electric_brake_on_a_short_climb():
    """b = 0.119 m/s^2 (the electric brake's 300 kW at 110 km/h) on a 1.53 % climb: braking along the
    curve pulls (a = -b, gentler than the gradient), coasting from a cruise end just before the
    braking point falls below the curve and meets it only on the level, ~2 s later. At p_floor the
    time jumps from 103.39 s to 105.51 s as s_cr passes 295 m, so 103.42 s is refused."""
    vehicle = electric(False, 76_331, 50_000, 300_000)
    track = fastrail.Track(stations_m=[0, 400], speed_limits=[(0, 400, 110 * KMH)], gradients=[(0, 348, 0.0153)],
                           dwell_s=10.0, return_journey=False)
    check_journey(vehicle, track, 0.196)
