"""Journey-level allocation of the running time (one marginal fuel price per second)."""

import math

import numpy as np
import pytest

import fastrail
from conftest import line, simple_vehicle
from fastrail.solve.allocation import FuelTimeModel, allocate_time
from fastrail.kernels.codes import CRUISE
from fastrail.track import KMH
from invariants import check_section

SETTINGS = fastrail.SearchSettings(p_tol=1e-6, method="paper")


def _level_two_runs():
    veh = simple_vehicle(regen_fraction=0.0, power_max_w=2e6, speed_max_m_s=60.0)
    trk = fastrail.Track(stations_m=[0.0, 12000.0, 32000.0], speed_limits=[(0.0, 32000.0, 250 / 3.6)],
                         return_journey=False)
    return veh, trk


@pytest.fixture(scope="module")
def level_allocation():
    veh, trk = _level_two_runs()
    return veh, trk, allocate_time(veh, trk, reserve=0.10, n_jobs=1, settings=SETTINGS)


@pytest.fixture(scope="module")
def graded_allocation(graded_line):
    veh = fastrail.load_vehicle("vt642")
    return veh, graded_line, allocate_time(veh, graded_line, reserve=0.10, n_jobs=1, method="paper")


@pytest.fixture(scope="module")
def mixed_allocation():
    """A 60 km/h town run and an open 120 km/h run with a climb: very different marginal fuel."""
    trk = fastrail.Track(stations_m=[0.0, 3000.0, 9000.0],
                         speed_limits=[(0.0, 3000.0, 60 * KMH), (3000.0, 9000.0, 120 * KMH)],
                         gradients=[(3500.0, 6000.0, 0.01)], return_journey=False)
    veh = fastrail.load_vehicle("vt642")
    return veh, trk, allocate_time(veh, trk, reserve=0.10, n_jobs=1, method="paper")


def test_marginal_energy_per_second_follows_optimal_control():
    """Holding speed V on the level costs R(V) D / eta for a time D / V, so at the optimum
    dE/dT = -V^2 R'(V) / eta = -m psi(V) / eta (psi(v) = v^2 r'(v), r = R / m)."""
    veh = simple_vehicle(regen_fraction=0.0, power_max_w=2e6, speed_max_m_s=60.0)
    trk = line(20000.0, 250.0)
    b, c = veh.davis_b_n_s_m, veh.davis_c_n_s2_m2
    for t in (440.0, 470.0):
        r = [fastrail.optimise(veh, trk, running_times_s=[tt], n_jobs=1, settings=SETTINGS).sections[0]
             for tt in (t - 2.0, t, t + 2.0)]
        de_dt = (r[2].energy_j - r[0].energy_j) / 4.0
        v_hold = r[1].p_va * veh.speed_max_m_s
        theory = -v_hold**2 * (b + 2.0 * c * v_hold) / veh.efficiency
        # central difference over +-2 s of a smooth curve, p_va resolved to 1e-6: measured 0.3 %
        assert de_dt == pytest.approx(theory, rel=0.01)


def test_optimal_allocation_equalises_the_hold_speed(level_allocation):
    """Two level runs of different length: one time price means one hold speed in both."""
    veh, trk, a = level_allocation
    v = [s.p_va * veh.speed_max_m_s for s in a.optimal.sections]
    u = [s.p_va * veh.speed_max_m_s for s in a.uniform.sections]
    for s in a.optimal.sections:
        assert np.sum(s.trajectory.regime == CRUISE) >= 20  # a genuine hold phase in each run
    # the uniform split holds different speeds; the allocation moves them together (the fuel-time
    # model through three samples is not exact: measured 0.8 % apart, from 1.7 %)
    assert abs(v[0] - v[1]) < 0.6 * abs(u[0] - u[1])
    assert v[0] == pytest.approx(v[1], rel=0.015)
    # the time price is theory's m psi(V) / eta at the mean hold speed: measured 0.6 % off (the
    # slope of a three-point fit over samples 1-2 s apart; the hold speeds differ by 0.5 %)
    vm = 0.5 * (v[0] + v[1])
    theory = vm**2 * (veh.davis_b_n_s_m + 2 * veh.davis_c_n_s2_m2 * vm) / veh.efficiency
    assert a.price_kg_s == pytest.approx(theory, rel=0.03)


@pytest.mark.parametrize("case", ["level_allocation", "graded_allocation", "mixed_allocation"])
def test_optimal_allocation_meets_the_total_and_never_costs_more(case, request):
    veh, trk, a = request.getfixturevalue(case)
    # both splits meet the same total within the searches' t_tol per subsection (so they may differ
    # from each other by twice that)
    for split in (a.optimal, a.uniform):
        assert split.running_time_s == pytest.approx(a.total_time_s, abs=fastrail.SearchSettings().time_tol_s * len(trk.sections))
    assert a.optimal.energy_kwh <= a.uniform.energy_kwh
    for sec, res in zip(trk.sections, a.optimal.sections):
        check_section(veh, sec, res, target=res.target_time_s)


def test_unequal_subsections_gain_from_the_allocation(mixed_allocation):
    """The town run's time is worth less fuel than the open run's: time moves to the open run."""
    veh, trk, a = mixed_allocation
    assert not a.fallback
    assert a.times_s[1] > a.uniform.sections[1].target_time_s + 5.0
    assert a.extra_saving_pct > 1.0  # measured 1.2 %
    times = np.array(a.times_s)
    assert not np.allclose(times, [s.target_time_s for s in a.uniform.sections], rtol=1e-3)


def test_builtin_line_diesel_and_hybrid():
    trk = fastrail.load_track("maintalbahn")
    done = {}
    for name in ("vt642", "vt642-hybrid"):
        veh = fastrail.load_vehicle(name)
        a = done[name] = allocate_time(veh, trk, n_jobs=2, method="paper")
        assert not a.fallback
        assert a.optimal.fuel_l < a.uniform.fuel_l
        assert a.optimal.running_time_s == pytest.approx(a.uniform.running_time_s, abs=0.03)
        for sec, res in zip(trk.sections, a.optimal.sections):
            check_section(veh, sec, res, target=res.target_time_s)
            if name == "vt642-hybrid":
                assert res.soc_end == pytest.approx(res.soc_start, abs=2e-5)
    # the same through optimise(), with the total stated explicitly
    veh, a = fastrail.load_vehicle("vt642"), done["vt642"]
    j = fastrail.optimise(veh, trk, allocation="optimal", total_time_s=a.total_time_s, method="paper")
    assert j.settings["allocation"] == "optimal"
    assert j.fuel_l == pytest.approx(a.optimal.fuel_l, rel=1e-9)


def test_windows_are_met(graded_line):
    veh = fastrail.load_vehicle("vt642")
    free = allocate_time(veh, graded_line, n_jobs=1, method="paper")
    arrive_1 = free.optimal.sections[0].time_s
    # ask for the first arrival 5 s earlier than the free optimum puts it
    latest = arrive_1 - 5.0
    a = allocate_time(veh, graded_line, n_jobs=1, windows=[(0, None, latest)], method="paper")
    assert a.optimal.sections[0].time_s <= latest + 0.01
    assert a.optimal.running_time_s == pytest.approx(free.optimal.running_time_s, abs=0.01)
    # a binding constraint can only cost fuel (the models are the same)
    assert a.optimal.fuel_kg >= free.optimal.fuel_kg - 1e-6
    # an arrival window later in the journey: cumulative time with the dwell at the stops
    dwell = graded_line.sections[0].dwell_after_s + graded_line.sections[1].dwell_after_s
    t3 = sum(s.time_s for s in free.optimal.sections[:3]) + dwell
    a = allocate_time(veh, graded_line, n_jobs=1, windows=[(2, t3 + 10.0, None)], method="paper")
    arrival = sum(s.time_s for s in a.optimal.sections[:3]) + dwell
    assert arrival >= t3 + 10.0 - 0.01


def test_uniform_with_a_total_time_scales_every_reserve(graded_line):
    veh = fastrail.load_vehicle("vt642")
    fastest = fastrail.time_optimal(veh, graded_line, method="paper")
    total = 1.2 * fastest.running_time_s
    j = fastrail.optimise(veh, graded_line, total_time_s=total, n_jobs=1, method="paper")
    ratios = [s.time_s / f.time_s for s, f in zip(j.sections, fastest.sections)]
    assert ratios == pytest.approx([1.2] * len(ratios), abs=1e-5)


def test_fit_is_exact_on_a_hyperbola_and_refuses_non_convex_samples():
    t = (100.0, 110.0, 120.0)
    f = [3.0 + 200.0 / (ti - 80.0) for ti in t]
    m = FuelTimeModel.fit(t, f)
    assert (m.alpha, m.beta, m.tau_s) == pytest.approx((3.0, 200.0, 80.0), rel=1e-9)
    assert m.time_at_price(200.0 / 35.0**2) == pytest.approx(115.0, rel=1e-12)
    assert FuelTimeModel.fit(t, (3.0, 2.0, 1.0)).frozen  # linear: no curvature to trade on
    assert FuelTimeModel.fit(t, (3.0, 2.0, 2.5)).frozen  # more time, more fuel
    assert FuelTimeModel.fit(t, (3.0, math.inf, 1.0)).frozen  # a failed sample


@pytest.mark.parametrize("kwargs,match", [
    ({"allocation": "best"}, "allocation must be"),
    ({"windows": [(0, None, 100.0)]}, "need allocation='optimal'"),
    ({"allocation": "optimal", "total_time_s": 10.0}, "total_time_s"),
    ({"allocation": "optimal", "windows": [(7, None, 100.0)]}, r"windows\[0\]\[0\]"),
    ({"allocation": "optimal", "windows": [(0, 200.0, 100.0)]}, "after latest_s"),
    ({"allocation": "optimal", "windows": [(0, float("nan"), 100.0)]}, "finite"),
    ({"allocation": "optimal", "windows": [(0, 100.0)]}, r"windows\[0\] must be"),
    ({"allocation": "optimal", "windows": [(0, None, 20.0)]}, "before the earliest possible arrival"),
])
def test_bad_allocation_input(graded_line, kwargs, match):
    with pytest.raises(fastrail.FastrailError, match=match):
        fastrail.optimise("vt642", graded_line, n_jobs=1, method="paper", **kwargs)


def test_ecms_with_allocation_stays_balanced_in_every_subsection():
    """Regression: at some allocated times ECMS's final SOC jumps across its start as x moves; the
    balance once closed its bracket on the jump and reported success 0.005 off. It must now refuse
    such a p_va (SEARCH_SOC_JUMP) and the optimum land on a balanced run."""
    veh = fastrail.load_vehicle("vt642-hybrid").replace(strategy="ecms")
    a = allocate_time(veh, fastrail.load_track("maintalbahn"), n_jobs=2, method="paper")
    tol = fastrail.SearchSettings().soc_tol
    for s in a.optimal.sections + a.uniform.sections:
        assert abs(s.soc_end - s.soc_start) <= tol * (1 + 1e-9), s.index
