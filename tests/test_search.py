"""The searches: bisection on s_cr, golden section on p_va, against tolerances, scipy and a scan."""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import fastrail
from fastrail.kernels.codes import SEARCH_OK
from fastrail.kernels.search import feasible_p_range, fuel_at, optimise_section, solve_cruise_end
from fastrail.kernels.section import NO_COAST, run
from fastrail.kernels.pack import max_steps_for, pack_limits, pack_section, pack_vehicle

S = fastrail.SearchSettings(method="paper")


def packed(vehicle, section):
    return pack_vehicle(vehicle), pack_section(section), max_steps_for(section)


def limits(ms):
    return pack_limits(S, ms)


@pytest.mark.parametrize("index", [0, 2, 4, 12, 20])
def test_bisection_meets_the_time_within_tolerance(vt642, maintalbahn, index):
    sec = maintalbahn.sections[index]
    veh, ps, ms = packed(vt642, sec)
    t_fast = run(veh, ps, sec.length_m, 1.0, NO_COAST, 1.0, 0.0, 0.5, ms).time_s
    target = 1.1 * t_fast
    pr = feasible_p_range(veh, ps, sec.length_m, 1.0, target, limits(ms))
    assert pr.status == SEARCH_OK and pr.p_min <= pr.p_max
    for p in np.linspace(pr.p_min, pr.p_max, 4):
        ce = solve_cruise_end(veh, ps, sec.length_m, p, 1.0, target, limits(ms))
        assert ce.status == SEARCH_OK
        assert abs(ce.time_s - target) <= S.time_tol_s
        # and the reported fuel is the fuel of that very run
        r = run(veh, ps, sec.length_m, p, ce.s_cr_m, 1.0, 0.0, 0.5, ms)
        assert r.time_s == ce.time_s and r.cost == ce.cost


@pytest.mark.parametrize("index", [1, 3, 5, 9, 17, 24])
def test_golden_section_beats_a_brute_force_scan(vt642, maintalbahn, index):
    sec = maintalbahn.sections[index]
    veh, ps, ms = packed(vt642, sec)
    target = 1.1 * run(veh, ps, sec.length_m, 1.0, NO_COAST, 1.0, 0.0, 0.5, ms).time_s
    r = optimise_section(veh, ps, sec.length_m, 1.0, target, 0.5, False, limits(ms))
    assert r.status == SEARCH_OK
    pr = feasible_p_range(veh, ps, sec.length_m, 1.0, target, limits(ms))
    assert pr.p_min - 1e-12 <= r.p_va <= pr.p_max + 1e-12
    scan = [fuel_at(veh, ps, sec.length_m, x, 1.0, target, 0.5, False, limits(ms)).cost
            for x in np.arange(np.ceil(pr.p_min * 100) / 100, pr.p_max, 0.01)]
    scan = [x for x in scan if np.isfinite(x)]
    assert scan, "the scan found no feasible p_va"
    assert r.cost <= min(scan) * 1.002


def test_golden_section_agrees_with_scipy_bounded(vt642, maintalbahn):
    sec = maintalbahn.sections[4]
    veh, ps, ms = packed(vt642, sec)
    target = 1.1 * run(veh, ps, sec.length_m, 1.0, NO_COAST, 1.0, 0.0, 0.5, ms).time_s
    pr = feasible_p_range(veh, ps, sec.length_m, 1.0, target, limits(ms))

    def fuel(x):
        return fuel_at(veh, ps, sec.length_m, x, 1.0, target, 0.5, False, limits(ms)).cost

    ref = minimize_scalar(fuel, bounds=(pr.p_min, pr.p_max), method="bounded", options={"xatol": 1e-6})
    r = optimise_section(veh, ps, sec.length_m, 1.0, target, 0.5, False, limits(ms))
    assert r.cost <= ref.fun * (1 + 1e-3)


def test_time_optimal_is_the_fastest_and_reserve_zero_is_feasible(vt642, maintalbahn):
    fast = fastrail.time_optimal(vt642, maintalbahn, method="paper")
    opt0 = fastrail.optimise(vt642, maintalbahn, reserve=0.0, n_jobs=1, method="paper")
    for f, o in zip(fast.sections, opt0.sections):
        assert abs(o.time_s - f.time_s) <= 0.1
        assert o.fuel_kg <= f.fuel_kg * (1 + 1e-6)
