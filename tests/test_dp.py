"""The DP global-optimum reference: kernel == twin, optimal-control theory, refinement, the
heuristic never beating it beyond its discretisation tolerance, bad input."""

import math

import numpy as np
import pytest

import fastrail
from conftest import line, simple_vehicle
from electric_cases import battery_electric, diesel_electric, electric_vehicle
from fastrail.kernels.codes import BRAKE, CRUISE
from fastrail.solve.sections import idle_fuel_rate_kg_s
from fastrail.studies.optimal_reference import DPGrid, build_problem, solve_compiled
from fastrail.testing.twin_dp import build_problem_reference, solve_reference
from fastrail.track import KMH


def twin_line():
    # a limit drop inside a stage, a limit rise on a boundary, a climb and a descent
    return fastrail.Track(stations_m=[0.0, 900.0],
                          speed_limits=[(0.0, 430.0, 60 * KMH), (430.0, 600.0, 40 * KMH), (600.0, 900.0, 70 * KMH)],
                          gradients=[(100.0, 470.0, 0.01), (470.0, 800.0, -0.015)], return_journey=False)


DE = diesel_electric()


@pytest.mark.parametrize("kind", ["simple", "simple-regen", "diesel", "diesel-electric"])
def test_kernel_equals_twin(kind, vt642):
    veh = {"simple": simple_vehicle(), "simple-regen": simple_vehicle(regen_fraction=0.6), "diesel": vt642,
           "diesel-electric": DE}[kind]
    sec = twin_line().sections[0]
    grid = DPGrid(ds_m=60.0, da_m_s2=0.05)
    p_k, p_t = build_problem(veh, sec, grid), build_problem_reference(veh, sec, grid)
    assert p_k.n_nodes == p_t.n_nodes and p_k.n_stages == p_t.n_stages
    scale = 1.0 if kind in ("diesel", "diesel-electric") else 1e-7  # time prices of the right order: kg/s, W
    for lam in (0.0, 0.01 / scale, 0.05 / scale):
        ck, fk, tk, nk = solve_compiled(p_k, lam)
        ct, ft, tt, nt = solve_reference(p_t, lam)
        # same discrete problem, same operations up to association: equal to rounding
        assert math.isfinite(ck)
        assert ck == pytest.approx(ct, rel=1e-9, abs=1e-6)
        assert fk == pytest.approx(ft, rel=1e-9, abs=1e-6)
        assert tk == pytest.approx(tt, rel=1e-9)
        np.testing.assert_array_equal(nk, nt)


def _level_case():
    veh = simple_vehicle(regen_fraction=0.0, power_max_w=2e6, speed_max_m_s=60.0)
    trk = line(12000.0, 250.0)
    t_min = fastrail.time_optimal(veh, trk, method="paper").sections[0].time_s
    return veh, trk, 1.10 * t_min


def test_level_track_matches_optimal_control_theory():
    """Howlett / Albrecht et al. ("The key principles of optimal train control"), level track, time
    price lambda: hold at V with lambda = V^2 R'(V) / eta (psi(V) = V^2 r'(V) per unit mass);
    without regeneration braking starts at full rate where coasting reaches U with
    lambda / U = (R(V) + V R'(V)) / eta, i.e. U = V^2 R'(V) / (R(V) + V R'(V)) (constant H)."""
    veh, trk, target = _level_case()
    ref = fastrail.optimal_reference(veh, trk, 0, target, grid=DPGrid(100.0, 0.005), refine=False)
    # the optimal sequence: accelerate - hold - coast - brake
    runs = [int(r) for i, r in enumerate(ref.regime) if i == 0 or r != ref.regime[i - 1]]
    assert runs[0] == fastrail.kernels.codes.ACCEL and runs[-1] == BRAKE
    assert fastrail.kernels.codes.CRUISE in runs and fastrail.kernels.codes.COAST in runs
    hold = ref.regime == CRUISE
    v_hold = float(np.median(ref.speed_m_s[:-1][hold]))
    assert v_hold < 0.99 * veh.speed_max_m_s  # an interior hold speed, where the theory applies
    A, B, C = veh.davis_a_n, veh.davis_b_n_s_m, veh.davis_c_n_s2_m2
    r_v, dr_v = A + B * v_hold + C * v_hold**2, B + 2 * C * v_hold
    lam_theory = v_hold**2 * dr_v / veh.efficiency
    # V is a grid node (v^2 step de, i.e. dv = de / 2V ~ 0.01 m/s), and lambda is resolved to the
    # price interval on which the DP's path is constant: measured agreement ~3e-4; 2e-3 allows
    # for the node quantisation of V (d lambda / lambda = (2 + V R''/R') dv / V ~ 1e-3 per node)
    assert ref.lam == pytest.approx(lam_theory, rel=2e-3)
    u_theory = v_hold**2 * dr_v / (r_v + v_hold * dr_v)
    u_dp = ref.speed_m_s[int(np.argmax(ref.regime == BRAKE))]
    # the switch happens on a stage boundary (100 m): the coasting speed changes by ~0.1 m/s
    # per stage there, and braking is at the grid's full rate; 2 % covers one stage
    assert u_dp == pytest.approx(u_theory, rel=0.02)
    braking = ref.regime == BRAKE
    decel = -np.diff(ref.speed_m_s**2)[braking] / (2 * ref.ds_m)
    # full rate to the grid's resolution, after the one stage in which coasting meets the curve
    assert np.all(decel[1:] >= veh.brake_decel_m_s2 - 2 * ref.grid.da_m_s2)


def test_refinement_converges():
    """Changes shrink as ds and da halve (graded, speed-limited line, simple vehicle)."""
    veh = simple_vehicle()
    trk = twin_line()
    target = 1.15 * fastrail.time_optimal(veh, trk, method="paper").sections[0].time_s
    costs = [fastrail.optimal_reference(veh, trk, 0, target, grid=DPGrid(40.0 / 2**n, 0.02 / 2**n),
                                        refine=False).energy_j for n in range(4)]
    changes = np.abs(np.diff(costs)) / costs[-1]
    assert changes[-1] < changes[0]
    assert changes[-1] < 0.01


LINES = {
    "level": line(5000.0, 120.0),
    "graded": fastrail.Track(stations_m=[0.0, 5000.0], speed_limits=[(0.0, 5000.0, 120 * KMH)],
                             gradients=[(1000.0, 2500.0, 0.012), (2500.0, 4000.0, -0.012)], return_journey=False),
    "limited": line(5000.0, extra_limits=[(0.0, 2000.0, 120 * KMH), (2000.0, 3000.0, 50 * KMH),
                                          (3000.0, 5000.0, 120 * KMH)]),
    # a 2.5 % descent under a 100 km/h limit: the heuristic holds its speed by braking downhill, the
    # optimum coasts into the descent (measured gap 44 %); a hump: climb 2 %, descend 2.5 % (2.8 %)
    "descent": fastrail.Track(stations_m=[0.0, 6000.0], speed_limits=[(0.0, 6000.0, 100 * KMH)],
                              gradients=[(1500.0, 3500.0, -0.025)], return_journey=False),
    "hump": fastrail.Track(stations_m=[0.0, 6000.0], speed_limits=[(0.0, 6000.0, 100 * KMH)],
                           gradients=[(1000.0, 2500.0, 0.02), (2500.0, 4000.0, -0.025)], return_journey=False),
}
VISIBLE_GAP = ("limited", "descent", "hump")


@pytest.mark.parametrize("name", sorted(LINES))
def test_heuristic_never_beats_reference(name):
    veh = simple_vehicle()
    trk = LINES[name]
    target = 1.10 * fastrail.time_optimal(veh, trk, method="paper").sections[0].time_s
    heur = fastrail.optimise(veh, trk, n_jobs=1, running_times_s=[target], method="paper").sections[0]
    ref = fastrail.optimal_reference(veh, trk, 0, target, grid=DPGrid(40.0, 0.01))
    assert ref.time_s <= target + 1e-9  # the profile meets the time
    assert math.isfinite(ref.refinement_change)
    # tolerance: the DP converges from above at first order, so its error is ~2x the change to
    # the refined grid; a third |change| and 0.1 % for the heuristic's own 1 s-step discretisation
    tol = 3.0 * abs(ref.refinement_change) + 1e-3
    gap = (heur.energy_j - ref.energy_j) / ref.energy_j
    assert gap >= -tol, (gap, tol)
    if name in VISIBLE_GAP:
        # the heuristic's single desired speed for the whole subsection is not optimal around a
        # limit drop or a steep descent: the gap is visible. (On the gentle graded line, measured
        # gap -0.3 % with a refinement change of 0.3 % at this grid: not resolved, so not asserted.)
        assert gap > tol


@pytest.mark.parametrize("index", [0, 1])
def test_diesel_reference_below_heuristic(index, vt642, maintalbahn, optimised_journey):
    heur = optimised_journey.sections[index]
    ref = fastrail.optimal_reference(vt642, maintalbahn, index, heur.time_s)
    assert ref.time_s <= heur.time_s + 1e-9
    assert ref.bracket[3] > heur.time_s or math.isnan(ref.bracket[3])
    tol = 3.0 * abs(ref.refinement_change) + 1e-3  # as above
    assert ref.fuel_kg <= heur.fuel_kg * (1.0 + tol)
    assert np.all(ref.speed_m_s <= maintalbahn.sections[index].max_limit_m_s + 1e-9)
    assert ref.speed_m_s[0] == 0.0 and ref.speed_m_s[-1] == 0.0
    assert np.sum(ref.dt_s) == pytest.approx(ref.time_s, rel=1e-12)


# a short subsection with a climb under one limit: the diesel-electric's reference in kg of fuel
DE_LINE = fastrail.Track(stations_m=[0.0, 3000.0], speed_limits=[(0.0, 3000.0, 80 * KMH)],
                         gradients=[(800.0, 1800.0, 0.01)], return_journey=False)


@pytest.fixture(scope="module")
def de_journey():
    return fastrail.optimise(DE, DE_LINE, n_jobs=1, method="paper")


def test_diesel_electric_reference_is_fuel_below_heuristic(de_journey):
    """The generator set's fuel table costs traction and idling, as in the step kernel (issue 14): the
    reference is fuel [kg] at the heuristic's time and does not exceed the heuristic's fuel."""
    heur = de_journey.sections[0]
    ref = fastrail.optimal_reference(DE, DE_LINE, 0, heur.time_s)
    assert ref.time_s <= heur.time_s + 1e-9
    assert ref.fuel_kg > 0.0 and ref.cost == ref.fuel_kg
    assert ref.energy_j == pytest.approx(ref.fuel_kg * DE.engine.fuel_lhv_j_kg, rel=1e-12)
    # at least the set's fuel for the auxiliaries alone over the run
    assert ref.fuel_kg > idle_fuel_rate_kg_s(DE) * ref.time_s
    tol = 3.0 * abs(ref.refinement_change) + 1e-3  # as for the hydro-mechanic diesel
    assert ref.fuel_kg <= heur.fuel_kg * (1.0 + tol)
    # measured: heuristic 3.510 kg, reference 3.447 kg (gap 1.8 %), refinement change -1.9 %
    assert (heur.fuel_kg - ref.fuel_kg) / ref.fuel_kg < 0.10  # the tractive-effort vehicles' bound


def test_diesel_electric_gap_report_in_kg(de_journey):
    rep = fastrail.optimality_gaps(DE, DE_LINE, de_journey, n_jobs=1, refine=False)
    (row,) = rep.rows
    assert rep.unit == "kg"
    assert row.heuristic == de_journey.sections[0].fuel_kg
    ref = fastrail.optimal_reference(DE, DE_LINE, 0, row.time_s, refine=False)
    assert row.reference == ref.fuel_kg
    assert row.gap == pytest.approx((row.heuristic - ref.fuel_kg) / ref.fuel_kg)


@pytest.mark.parametrize("make", [electric_vehicle, battery_electric], ids=["electric", "battery-electric"])
def test_electric_reference_is_energy_below_heuristic(make):
    """The wire-fed and battery-electric vehicles cost energy [J]: the time price scales with their
    power (it once fell through to the diesel's fuel price, 0 for them, and the reference refused a
    feasible time: "its fastest takes 13416 s")."""
    vehicle = make()
    heur = fastrail.optimise(vehicle, DE_LINE, n_jobs=1, method="paper").sections[0]
    ref = fastrail.optimal_reference(vehicle, DE_LINE, 0, heur.time_s)
    assert ref.time_s <= heur.time_s + 1e-9
    assert ref.energy_j > 0.0
    tol = 3.0 * abs(ref.refinement_change) + 1e-3  # as for the hydro-mechanic diesel
    assert ref.energy_j <= heur.energy_j * (1.0 + tol)


def test_gap_report(vt642, maintalbahn, optimised_journey):
    rep = fastrail.optimality_gaps(vt642, maintalbahn, optimised_journey, n_jobs=1, refine=False, indices=[1])
    (row,) = rep.rows
    assert row.heuristic == optimised_journey.sections[1].fuel_kg
    assert row.gap == pytest.approx((row.heuristic - row.reference) / row.reference)
    text = fastrail.format_gaps(rep)
    assert "gap" in text and "all" in text


def test_bad_input(vt642, maintalbahn):
    with pytest.raises(fastrail.FastrailError, match="index"):
        fastrail.optimal_reference(vt642, maintalbahn, 26, 100.0)
    with pytest.raises(fastrail.InfeasibleError, match="minimum running time"):
        fastrail.optimal_reference(vt642, maintalbahn, 0, 100.0)
    with pytest.raises(fastrail.FastrailError, match="grid.ds_m"):
        DPGrid(ds_m=0.1)
    with pytest.raises(fastrail.FastrailError, match="grid.da_m_s2"):
        DPGrid(da_m_s2=2.0)
    with pytest.raises(fastrail.FastrailError, match="target_time_s"):
        fastrail.optimal_reference(vt642, maintalbahn, 0, -5.0)
    with pytest.raises(fastrail.FastrailError, match="grid must be"):
        fastrail.optimal_reference(vt642, maintalbahn, 0, 200.0, grid=(20, 0.01))
