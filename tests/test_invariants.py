"""Invariants on every kind of run: time-optimal, fuel-optimised, single evaluations, graded lines."""

import numpy as np
import pytest

import fastrail
from conftest import simple_vehicle
from invariants import check_section


def test_time_optimal_journey_invariants(vt642, maintalbahn, time_optimal_journey):
    j = time_optimal_journey
    assert len(j.sections) == 26
    assert abs(j.distance_m - 74338.0) <= 50.0
    for sec, res in zip(maintalbahn.sections, j.sections):
        assert res.index == sec.index
        check_section(vt642, sec, res)
        assert res.p_va == 1.0
        # time-optimal: no coasting at all
        assert not np.any(res.trajectory.regime == fastrail.kernels.codes.COAST)


def test_optimised_journey_invariants(vt642, maintalbahn, time_optimal_journey, optimised_journey):
    for sec, fast, res in zip(maintalbahn.sections, time_optimal_journey.sections, optimised_journey.sections):
        check_section(vt642, sec, res, target=1.1 * fast.time_s)
        assert res.fuel_kg < fast.fuel_kg
    # totals add the dwell and the fuel burnt standing
    j = optimised_journey
    assert np.isclose(j.time_s, sum(s.time_s for s in j.sections) + sum(j.dwell_s))
    assert j.fuel_l > sum(s.fuel_l for s in j.sections)
    assert np.isclose(sum(j.dwell_s), maintalbahn.dwell_total_s())


def test_graded_line_all_kinds_of_run(vt642, graded_line):
    fast = fastrail.time_optimal(vt642, graded_line, method="paper")
    opt = fastrail.optimise(vt642, graded_line, reserve=0.15, n_jobs=1, method="paper")
    for sec, f, o in zip(graded_line.sections, fast.sections, opt.sections):
        check_section(vt642, sec, f)
        check_section(vt642, sec, o, target=1.15 * f.time_s)
        assert o.fuel_kg < f.fuel_kg
    one = fastrail.evaluate_section(vt642, graded_line, 1, 0.7, method="paper")
    check_section(vt642, graded_line.sections[1], one)
    timed = fastrail.evaluate_section(vt642, graded_line, 0, 0.6, target_time_s=fast.sections[0].time_s * 1.2, method="paper")
    check_section(vt642, graded_line.sections[0], timed, target=fast.sections[0].time_s * 1.2)


def test_downhill_cruise_brakes_to_hold_the_limit(vt642):
    from conftest import line

    trk = line(6000.0, 80.0, gradients=[(500.0, 5500.0, -0.025)])
    res = fastrail.time_optimal(vt642, trk, method="paper").sections[0]
    check_section(vt642, trk.sections[0], res)
    tr = res.trajectory
    holding = (tr.regime == fastrail.kernels.codes.CRUISE) & (tr.s_m > 1500) & (tr.s_m < 5000)
    assert holding.any()
    assert np.all(tr.braking_force_n[holding] > 0.0)


@pytest.mark.parametrize("reserve", [0.0, 0.05, 0.3, 1.0])
def test_simple_vehicle_invariants(reserve, graded_line):
    veh = simple_vehicle(regen_fraction=0.3)
    fast = fastrail.time_optimal(veh, graded_line, method="paper")
    opt = fastrail.optimise(veh, graded_line, reserve=reserve, n_jobs=1, method="paper")
    assert opt.fuel_l is None and fast.fuel_l is None
    for sec, f, o in zip(graded_line.sections, fast.sections, opt.sections):
        check_section(veh, sec, f)
        check_section(veh, sec, o, target=(1 + reserve) * f.time_s)
    assert opt.energy_kwh <= fast.energy_kwh + 1e-9


def test_short_section_below_braking_distance(vt642):
    from conftest import line

    trk = line(150.0, 120.0)  # far shorter than the braking distance from line speed
    res = fastrail.time_optimal(vt642, trk, method="paper").sections[0]
    check_section(vt642, trk.sections[0], res)
    assert res.trajectory.v_m_s.max() < 120 / 3.6
