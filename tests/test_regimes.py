"""The eco regime family (issue 14, item 2): coasting into every limit drop, rolling down steep descents.

``method="eco"`` runs the paper's family (cruise at p_va x limit, coast from s_cr, brake along the
real braking curves) but where the run meets the coasting curve of a limit drop ahead it coasts
along it into the drop (``kernels.coasting``) instead of cruising on and braking, and it never brakes
to hold a speed below the limit: where holding it would need the brake (a descent steeper than the
coasting equilibrium) or the train runs above it, it rolls freely, braking only at the limit, until it
is back at the hold speed; ahead of a steep descent it coasts from the descent's locus of coasting
points (``kernels.coasting.build_descent_locus``, ``tests/test_descent_locus.py``). Checked here: on
the 6 km line with an 80 km/h drop, on an 8 km line with a 2.5 % descent, a hump and a dip, at reserves
of 5-20 %, it is within 1 % of the DP optimum and never worse than the paper's family, where the
paper's is several % (the descent: 10-67 %) above; limits and the stop hold; the twin equals the
kernel; on level track without drops it is the curve method's paper family exactly.
"""

import numpy as np
import pytest

import fastrail
from fastrail.errors import FastrailError
from fastrail.kernels import layout as L
from fastrail.kernels.pack import max_steps_for, pack_vehicle
from fastrail.kernels.pack_braking import packed_section
from fastrail.kernels.section import NO_COAST, simulate
from fastrail.results import BATTERY_FIELDS, ELECTRIC_FIELDS, HYBRID_FIELDS, TRAJECTORY_FIELDS
from fastrail.studies.optimal_reference import DPGrid, optimal_reference
from fastrail.testing import twin
from fastrail.track import KMH

from conftest import simple_vehicle
from electric_cases import electric_vehicle
from invariants import check_section
from test_feasible_timetables import electric as probe_electric

DROP = fastrail.Track(stations_m=[0.0, 6000.0],
                      speed_limits=[(0, 2500, 120 * KMH), (2500, 3500, 80 * KMH), (3500, 6000, 120 * KMH)],
                      return_journey=False)
LEVEL = fastrail.Track(stations_m=[0.0, 6000.0], speed_limits=[(0, 6000, 120 * KMH)], return_journey=False)
# drops on a graded line, one of them at the foot of a descent steeper than the coasting equilibrium
GRADED = fastrail.Track(stations_m=[0.0, 7000.0],
                        speed_limits=[(0, 2000, 120 * KMH), (2000, 3000, 70 * KMH), (3000, 5000, 120 * KMH),
                                      (5000, 5800, 90 * KMH), (5800, 7000, 120 * KMH)],
                        gradients=[(0, 1200, 0.005), (1200, 2000, -0.004), (2000, 4200, 0.0), (4200, 5000, -0.02),
                                   (5000, 7000, 0.0)],
                        return_journey=False)
# a 2.5 % descent under 100 km/h (steeper than the coasting equilibrium at any speed), a hump (2 % up,
# 2.5 % down) and a dip (2 % down, 2 % up)
DESCENT = fastrail.Track(stations_m=[0.0, 8000.0], speed_limits=[(0, 8000, 100 * KMH)],
                         gradients=[(2000, 5000, -0.025)], return_journey=False)
HUMP = fastrail.Track(stations_m=[0.0, 6000.0], speed_limits=[(0, 6000, 100 * KMH)],
                      gradients=[(1000, 2500, 0.02), (2500, 4000, -0.025)], return_journey=False)
DIP = fastrail.Track(stations_m=[0.0, 6000.0], speed_limits=[(0, 6000, 100 * KMH)],
                     gradients=[(1500, 3000, -0.02), (3000, 4500, 0.02)], return_journey=False)
VEHICLES = {"simple": simple_vehicle(), "electric": electric_vehicle()}
# the DP grid of the reference (40 m, 0.01 m/s^2): its refinement change on the drop line is -0.3 ...
# -0.6 % (measured; a finer grid takes minutes per case), so the reference is the refined grid's cost
# (the better estimate; the DP converges from above)
GRID = DPGrid(40.0, 0.01)


def limit_at(sec, s):
    i = np.searchsorted(sec.limit_x_m, s, side="right") - 1
    return sec.limit_v_m_s[np.maximum(i, 0)]


def test_method_is_checked():
    with pytest.raises(FastrailError, match="method"):
        fastrail.SearchSettings(method="mareco")
    with pytest.raises(FastrailError, match="method"):
        fastrail.optimise(simple_vehicle(), DROP, n_jobs=1, method="fast")
    with pytest.raises(FastrailError, match="coast_descents"):
        fastrail.SearchSettings(method="eco", coast_descents="yes")


def test_eco_takes_the_cheapest_of_its_variants_per_subsection():
    """On the dip at a 5 % reserve ``optimise`` takes the cheapest of the eco family with and without
    coasting ahead of the descent and the paper's family on the braking curves. Coasting ahead along the
    coast of Pontryagin's conditions (``kernels.coasting.descent_entry``) wins there: measured 6.7 % below
    the variant without it (before, coasting to reach the foot at the limit cost 3 % more than not)."""
    vehicle = VEHICLES["simple"]
    t = fastrail.time_optimal(vehicle, DIP, method="paper").sections[0].time_s * 1.05
    eco = fastrail.optimise(vehicle, DIP, running_times_s=[t], n_jobs=1, method="eco").sections[0]
    drops = fastrail.optimise(vehicle, DIP, running_times_s=[t], n_jobs=1,
                              settings=fastrail.SearchSettings(method="eco", coast_descents=False)).sections[0]
    curve = fastrail.optimise(vehicle, DIP, running_times_s=[t], n_jobs=1, braking="curve", method="paper").sections[0]
    assert eco.energy_j <= drops.energy_j and eco.energy_j <= curve.energy_j
    assert abs(eco.time_s - t) <= fastrail.SearchSettings().time_tol_s
    assert eco.energy_j < 0.97 * drops.energy_j, eco.energy_j / drops.energy_j
    # and it does coast ahead: no traction from 1000 m, over the 500 m before the descent (1500 m) and on it
    tr = eco.trajectory
    ahead = (tr.s_m > 1000.0) & (tr.s_m < 2900.0)
    assert np.all(tr.traction_force_n[ahead] < 1e-6)


def drop_runs(name, reserve):
    """(paper, eco, DP reference) on the drop line at the paper method's minimum time x (1 + reserve)."""
    vehicle = VEHICLES[name]
    t = fastrail.time_optimal(vehicle, DROP, method="paper").sections[0].time_s * (1.0 + reserve)
    paper = fastrail.optimise(vehicle, DROP, running_times_s=[t], n_jobs=1, method="paper").sections[0]
    eco = fastrail.optimise(vehicle, DROP, running_times_s=[t], n_jobs=1, method="eco").sections[0]
    return t, paper, eco, optimal_reference(vehicle, DROP, 0, t, grid=GRID)


@pytest.mark.parametrize("reserve", [0.05, 0.10, 0.20])
def test_eco_coasts_into_the_drop_near_the_optimum(reserve):
    """The simple vehicle (the DP reference refuses the electric test vehicle: on its 40 m grid the
    DP's fastest run takes 13416 s for a 225 s section -- not investigated here). At a 5 % reserve the
    optimum coasts into the drop and then brakes (the DP from ~88 km/h); the eco family does too, from
    the coast-to-brake speed of its time price (p_va above 1; before it coasted all the way: +2.5 %)."""
    t, paper, eco, ref = drop_runs("simple", reserve)
    assert abs(ref.refinement_change) < 1e-2, ref.refinement_change
    assert abs(eco.time_s - t) <= fastrail.SearchSettings().time_tol_s
    assert eco.energy_j <= paper.energy_j, eco.energy_j / paper.energy_j
    assert eco.energy_j <= ref.refined_cost * 1.01, eco.energy_j / ref.refined_cost
    # not below the DP by more than its grid's error (as on the descents, below)
    assert eco.energy_j >= ref.refined_cost * (1.0 - 3.0 * abs(ref.refinement_change) - 1e-3), \
        (eco.energy_j / ref.refined_cost, ref.refinement_change)
    tr = eco.trajectory
    braking = tr.braking_force_n > 1e-6
    before = braking & (tr.s_m < 2500.0)
    if reserve == 0.05:
        # coast, then brake into the drop: braking starts above the limit, after a coast
        assert np.any(before)
        first = np.flatnonzero(before)[0]
        assert tr.v_m_s[first] > 80 * KMH + 1.0
        assert tr.traction_force_n[first - 1] < 1e-6
    else:
        assert not np.any(before)  # with time to spare it coasts all the way into the drop


@pytest.mark.parametrize("name", list(VEHICLES))
def test_eco_coasts_into_the_drop_and_holds_the_limit(name):
    vehicle = VEHICLES[name]
    t = fastrail.time_optimal(vehicle, DROP, method="paper").sections[0].time_s * 1.05
    paper = fastrail.optimise(vehicle, DROP, running_times_s=[t], n_jobs=1, method="paper").sections[0]
    eco = fastrail.optimise(vehicle, DROP, running_times_s=[t], n_jobs=1, method="eco").sections[0]
    curve = fastrail.optimise(vehicle, DROP, running_times_s=[t], n_jobs=1, braking="curve", method="paper").sections[0]
    assert abs(eco.time_s - t) <= fastrail.SearchSettings().time_tol_s
    # never worse than the paper's family on the same braking curves, also at 5 % (where the eco family
    # alone cannot run fast enough and the subsection falls back to it)
    assert eco.energy_j <= curve.energy_j
    if name == "simple":
        assert eco.energy_j <= paper.energy_j
    # (electric: measured +0.7 % above the paper's constant-deceleration braking at this time -- the
    # braking curves' effect with regeneration (issue 14 item 1), not the regime's)
    for res in (eco, fastrail.optimise(vehicle, DROP, reserve=0.2, n_jobs=1, method="eco").sections[0]):
        # the limit holds and the train stops on the station
        sec, tr = DROP.sections[0], res.trajectory
        assert np.all(tr.v_m_s <= limit_at(sec, tr.s_m) + 1e-6)
        assert tr.s_end_m == pytest.approx(sec.length_m, abs=1e-6)
    # at a 20 % reserve it coasts into the drop: no braking work before the drop's position (at 5 % the
    # electric vehicle's subsection is the curve method's fallback, which brakes there)
    before = tr.s_m < 2500.0 - 1.0
    assert np.all(tr.braking_force_n[before] < 1e-6)


@pytest.mark.parametrize("name", list(VEHICLES))
def test_limits_and_stop_on_a_graded_line(name):
    vehicle = VEHICLES[name]
    sec = GRADED.sections[0]
    for reserve in (0.05, 0.2):
        journey = fastrail.optimise(vehicle, GRADED, reserve=reserve, n_jobs=1, method="eco")
        tr = journey.sections[0].trajectory
        assert np.all(tr.v_m_s <= limit_at(sec, tr.s_m) + 1e-6)
        assert tr.s_end_m == pytest.approx(sec.length_m, abs=1e-6)


def graded_runs(track, reserve):
    """(target, paper, eco, DP reference) of the simple vehicle on ``track`` at the paper method's minimum
    time x (1 + reserve)."""
    vehicle = VEHICLES["simple"]
    t = fastrail.time_optimal(vehicle, track, method="paper").sections[0].time_s * (1.0 + reserve)
    paper = fastrail.optimise(vehicle, track, running_times_s=[t], n_jobs=1, method="paper").sections[0]
    eco = fastrail.optimise(vehicle, track, running_times_s=[t], n_jobs=1, method="eco").sections[0]
    return t, paper, eco, optimal_reference(vehicle, track, 0, t, grid=GRID)



@pytest.mark.parametrize("track, reserve", [
    (DESCENT, 0.10), (DESCENT, 0.20), (HUMP, 0.05), (HUMP, 0.10), (DIP, 0.20),
    (DESCENT, 0.05), (DIP, 0.05), (DIP, 0.10),
], ids=["descent-10", "descent-20", "hump-5", "hump-10", "dip-20", "descent-5", "dip-5", "dip-10"])
def test_eco_rolls_down_steep_descents_near_the_optimum(track, reserve):
    """Where the paper's family holds its speed with the brake downhill (measured 31 % and 67 % above the
    DP on the descent at 10 % and 20 %), the eco family rolls freely."""
    t, paper, eco, ref = graded_runs(track, reserve)
    # the DP's change to its 2x refined grid (whose cost is ``refined_cost``) is up to 1.1 % on the descent; on
    # that grid refined once more it changes by only 0.06 % (10 %) and 0.45 % (20 %) (measured, minutes a case)
    assert abs(ref.refinement_change) < 1.5e-2, ref.refinement_change
    assert abs(eco.time_s - t) <= fastrail.SearchSettings().time_tol_s
    assert eco.energy_j <= paper.energy_j, eco.energy_j / paper.energy_j
    # within 1 % of the DP's refined cost, and not below it by more than the grid's error (the DP converges
    # from above at first order: ~2x its refinement change, a third more, and 0.1 % for the 1 s steps)
    assert eco.energy_j <= ref.refined_cost * 1.01, eco.energy_j / ref.refined_cost
    assert eco.energy_j >= ref.refined_cost * (1.0 - 3.0 * abs(ref.refinement_change) - 1e-3)


@pytest.mark.parametrize("name", list(VEHICLES))
def test_eco_brakes_on_a_descent_only_at_the_limit(name):
    """No braking below the limit before the foot of the descent; the limit holds and the stop is met."""
    vehicle = VEHICLES[name]
    sec = DESCENT.sections[0]
    for reserve in (0.1, 0.2):
        tr = fastrail.optimise(vehicle, DESCENT, reserve=reserve, n_jobs=1, method="eco").sections[0].trajectory
        limit = limit_at(sec, tr.s_m)
        assert np.all(tr.v_m_s <= limit + 1e-6)
        assert tr.s_end_m == pytest.approx(sec.length_m, abs=1e-6)
        # a step that brakes ahead of the foot (5000 m) starts, or ends, at the limit
        braking = (tr.braking_force_n > 1e-6) & (tr.s_m < 5000.0)
        v_end = np.append(tr.v_m_s[1:], 0.0)
        assert np.all(np.maximum(tr.v_m_s, v_end)[braking] >= limit[braking] - 1e-6)
        # and it reaches the limit there, where the paper's family holds p_va x v_max below it
        assert np.max(tr.v_m_s[(tr.s_m > 2000.0) & (tr.s_m < 5000.0)]) >= 100 * KMH - 1e-6


TWIN_VEHICLES = {**VEHICLES, "vt642": fastrail.load_vehicle("vt642")}


@pytest.mark.parametrize("name", list(TWIN_VEHICLES))
@pytest.mark.parametrize("track, kind", [(DROP, "eco"), (GRADED, "eco"), (DESCENT, "eco"), (DIP, "eco"),
                                         (DIP, "eco-drops")],
                         ids=["drop", "graded", "descent", "dip", "dip-without-coasting-ahead"])
def test_twin_equals_kernel(name, track, kind):
    vehicle = TWIN_VEHICLES[name]
    sec = track.sections[0]
    veh = pack_vehicle(vehicle)
    psec = packed_section(sec, vehicle, kind)
    n = max_steps_for(sec)
    differs = 0
    # (p_va above 1: the eco family's higher time prices, whose coasting curves end on a drop's braking curve)
    for p_va, s_cr in [(1.0, NO_COAST), (0.8, 4500.0), (0.7, 1000.0), (0.6, NO_COAST), (0.5, 3000.0), (1.5, 4500.0),
                       (1.2, NO_COAST)]:
        rec = np.zeros((L.NREC, n))
        r = simulate(veh, psec, sec.length_m, p_va, s_cr, 1.0, 0.0, 0.5, n, rec)
        ref, record = twin.simulate_reference(vehicle, sec, p_va, s_cr, braking=kind)
        assert r.status == ref.status == 0
        assert r.steps == ref.steps
        for field in ("time_s", "cost", "traction_work_j", "braking_work_j", "s_end_m", "recuperated_j"):
            assert getattr(r, field) == pytest.approx(getattr(ref, field), rel=1e-9, abs=1e-9), field
        for field, values in record.items():
            row = {**TRAJECTORY_FIELDS, **HYBRID_FIELDS, **ELECTRIC_FIELDS, **BATTERY_FIELDS}[field][0]
            np.testing.assert_allclose(values, rec[row, :r.steps], rtol=1e-9, atol=1e-9, err_msg=field)
        curve = simulate(veh, packed_section(sec, vehicle, "curve"), sec.length_m, p_va, s_cr, 1.0, 0.0, 0.5, n,
                         np.zeros((L.NREC, 0)))
        differs += abs(r.time_s - curve.time_s) > 1e-6  # the eco run coasted into a drop or rolled downhill
    assert differs >= 2  # the family differs from the curve method's on these lines


def test_a_train_at_the_limit_meets_a_descents_coasting_curve_where_it_passes_the_limit():
    """Found by the feasible-timetable fuzz with the eco default: a 1 m descent of 0.31 % (just steeper
    than the resistance at 40 km/h) 53 m after departure. Its coasting curve passes the limit on the level
    just before it; a train holding the limit met it there from below but was judged off it (the
    on-curve test of a descent's curve took the gap's sign for the descent itself), cruised, met it again
    at once: zero-length phases to the step cap ("the search failed (status 3)"). Kernel and twin alike."""
    vehicle = probe_electric(True, 70_000, 50_000, 300_000)
    track = fastrail.Track(stations_m=[0, 400], speed_limits=[(0, 400, 40 * KMH)], gradients=[(53, 54, -0.0031)],
                           dwell_s=10.0, return_journey=False)
    (sec,) = track.sections
    veh, psec, n = pack_vehicle(vehicle), packed_section(sec, vehicle, "eco"), max_steps_for(sec)
    for p_va, s_cr in [(0.115, 100.0), (0.115, NO_COAST), (0.1, 200.0)]:
        rec = np.zeros((L.NREC, n))
        r = simulate(veh, psec, sec.length_m, p_va, s_cr, 1.0, 0.0, 0.5, n, rec)
        ref, _ = twin.simulate_reference(vehicle, sec, p_va, s_cr, braking="eco")
        assert r.status == ref.status == 0 and r.steps == ref.steps
        assert r.time_s == pytest.approx(ref.time_s, rel=1e-9) and r.cost == pytest.approx(ref.cost, rel=1e-9)
    journey = fastrail.optimise(vehicle, track, reserve=0.02, n_jobs=1, method="eco")
    (res,) = journey.sections
    assert abs(res.time_s - res.target_time_s) <= fastrail.SearchSettings().time_tol_s
    check_section(vehicle, sec, res, target=res.target_time_s, curves=True)


def test_off_the_braking_curve_at_a_drop_on_a_descent_the_eco_family_rolls():
    """Found by the long pipeline fuzz: braking into a 10 km/h limit drop half way down a 3.125 % descent, at a
    hold speed below it (p_va = 0.05: 6 km/h), the phase after the drop cruised down to the hold speed at the
    comfort limit, 3 % beyond the VT642's full brake on the descent; the eco family's rule (never brake to
    hold a speed below the limit) was looked at before the braking decision that ended the braking. Now it
    rolls there too. On 817c154 too; kernel and twin alike."""
    vehicle = fastrail.load_vehicle("vt642")
    # the fuzzed line as it was found (a rounded copy of its subsection ends the braking step elsewhere)
    stations = [0.0, 101.0, 1101.0, 2444.0, 5777.0, 10673.0, 17244.0, 24559.0, 36742.0, 49459.0, 64154.0]
    track = fastrail.Track(stations_m=stations,
                           speed_limits=[(0.0, 32988.186895978724, 10 * KMH),
                                         (32988.186895978724, 64154.0, 8.883273139578181)],
                           gradients=[(32932.0, 40932.0, 0.03125)], return_journey=True)
    # station 8 -> station 7: down the 3.125 % to the drop 3754 m from the start
    (sec,) = [x for x in track.sections if (x.origin, x.destination) == ("station 8", "station 7")]
    cap = vehicle.brake_decel_m_s2 * vehicle.rot_factor * vehicle.mass_kg
    veh, psec, n = pack_vehicle(vehicle), packed_section(sec, vehicle, "eco"), max_steps_for(sec)
    rec = np.zeros((L.NREC, n))
    r = simulate(veh, psec, sec.length_m, 0.05, 11740.1, 1.0, 0.0, 0.5, n, rec)
    ref, _ = twin.simulate_reference(vehicle, sec, 0.05, 11740.1, braking="eco")
    assert r.status == ref.status == 0 and r.steps == ref.steps
    assert r.time_s == pytest.approx(ref.time_s, rel=1e-9) and r.cost == pytest.approx(ref.cost, rel=1e-9)
    s_next = np.append(rec[L.REC_S, 1:r.steps], r.s_end_m)
    braking = rec[L.REC_F_BRAKE, :r.steps][s_next < sec.length_m - 1.0]
    assert braking.max() <= cap * (1 + 1e-6)


@pytest.mark.parametrize("name", list(VEHICLES))
def test_without_limit_drops_eco_is_the_curve_method(name):
    """On level track without drops the eco family is the paper's family on the braking curves, bit for bit;
    ``optimise`` then takes it, or for a vehicle that recuperates the paper's gentler constant deceleration
    where that is cheaper."""
    from fastrail.solve.sections import search_rows

    vehicle = VEHICLES[name]
    for reserve in (0.05, 0.15):
        curve = fastrail.optimise(vehicle, LEVEL, reserve=reserve, n_jobs=1, braking="curve", method="paper")
        paper = fastrail.optimise(vehicle, LEVEL, running_times_s=[curve.sections[0].target_time_s], n_jobs=1,
                                  method="paper")
        eco = fastrail.optimise(vehicle, LEVEL, reserve=reserve, n_jobs=1, method="eco")
        a, b = curve.sections[0], eco.sections[0]
        family = search_rows(vehicle, LEVEL, [a.target_time_s], 1, 1.0, False, fastrail.SearchSettings(method="eco"))
        assert family == search_rows(vehicle, LEVEL, [a.target_time_s], 1, 1.0, False,
                                     fastrail.SearchSettings(method="paper", braking="curve"))
        if vehicle.can_optimise_braking and paper.sections[0].energy_j < a.energy_j:
            a = paper.sections[0]
        assert (a.p_va, a.s_cr_m, a.time_s, a.energy_j) == (b.p_va, b.s_cr_m, b.time_s, b.energy_j)


def test_the_eco_family_is_searched_once_where_it_is_the_curve_method():
    """``eco_fallback`` skips the curve method's search where the eco family's run is that method's (no
    drop, nothing steeper than the resistance at rest); the other sections keep it."""
    from fastrail.kernels.pack_braking import eco_is_curve
    from fastrail.solve.sections import search_rows

    vehicle = VEHICLES["simple"]
    mild = fastrail.Track(stations_m=[0.0, 6000.0], speed_limits=[(0, 6000, 100 * KMH)],
                          gradients=[(1000, 5000, -0.0005)], return_journey=False)
    assert vehicle.davis_a_n / (vehicle.mass_kg * 9.81) > 0.0005  # below the resistance at rest
    assert eco_is_curve(LEVEL.sections[0], vehicle) and eco_is_curve(mild.sections[0], vehicle)
    for line in (DROP, DESCENT, HUMP, DIP, GRADED):
        assert not eco_is_curve(line.sections[0], vehicle)
    for line in (LEVEL, mild):
        t = 1.1 * fastrail.time_optimal(vehicle, line).sections[0].time_s
        assert search_rows(vehicle, line, [t], 1, 1.0, False, fastrail.SearchSettings()) == search_rows(
            vehicle, line, [t], 1, 1.0, False, fastrail.SearchSettings(method="paper", braking="curve"))


def test_time_continuous_in_p_va_across_the_coasting_entry():
    """The entry onto the coasting curve cuts the step exactly: time and energy change smoothly with p_va."""
    vehicle = VEHICLES["simple"]
    sec = DROP.sections[0]
    veh, psec, n = pack_vehicle(vehicle), packed_section(sec, vehicle, "eco"), max_steps_for(sec)
    ps = np.linspace(0.70, 0.75, 51)
    rs = [simulate(veh, psec, sec.length_m, p, NO_COAST, 1.0, 0.0, 0.5, n, np.zeros((L.NREC, 0))) for p in ps]
    t = np.array([r.time_s for r in rs])
    e = np.array([r.cost for r in rs])
    assert np.max(np.abs(np.diff(t))) < 0.1  # ~0.02 s per step of p_va here; a missed cut jumps ~1 s
    assert np.max(np.abs(np.diff(e))) / e.mean() < 2e-3


INVARIANT_VEHICLES = {**TWIN_VEHICLES, "vt642-hybrid": fastrail.load_vehicle("vt642-hybrid")}
INVARIANT_TRACKS = {"dip": DIP, "descent": DESCENT, "hump": HUMP, "graded": GRADED}
CHARGING_OVER_FULL_LOAD = pytest.mark.xfail(strict=True, reason=(
    "found here, not the eco family's (method='paper' alike): where the SOC balance needs x > 1 (the M/G drives "
    "alone, a steep descent recharges), the acceleration drains the battery to its floor; there the M/G must "
    "generate for the electric auxiliaries (mode 4) while the engine is already at full load for traction, "
    "3.8 % above its full-load torque (1499 against 1444 Nm). The force of the phase would have to leave that "
    "power to the M/G; not fixed yet (the built-in line, level, never needs x > 1)"))


@pytest.mark.parametrize("name, track", [
    pytest.param(n, t, marks=CHARGING_OVER_FULL_LOAD) if (n, t) == ("vt642-hybrid", "descent") else (n, t)
    for n in INVARIANT_VEHICLES for t in INVARIANT_TRACKS])
def test_eco_runs_keep_the_invariants(name, track):
    """Energy balance at the wheel, limits, the stop and the time on the graded shapes, every vehicle
    kind (the hybrid also balances its SOC): coasting into drops and descents and rolling downhill book
    no force and must still close the balance."""
    vehicle, line = INVARIANT_VEHICLES[name], INVARIANT_TRACKS[track]
    journey = fastrail.optimise(vehicle, line, reserve=0.1, n_jobs=1, method="eco")
    for sec, res in zip(line.sections, journey.sections):
        check_section(vehicle, sec, res, target=res.target_time_s, curves=True)
        if vehicle.hybrid_active:
            assert abs(res.soc_end - res.soc_start) <= fastrail.SearchSettings().soc_tol


@pytest.mark.parametrize("v_price, v_hold", [(40.0, 27.0), (50.0, 30.0), (30.0, 20.0)])
def test_coast_to_brake_speed_is_pontryagins(v_price, v_hold):
    """The coast-to-brake speed of a limit drop (kernels.coasting.drop_brake_speed, the twin's alike) is where
    the adjoint of the speed, integrated along the coast from q = -V (the coast starts) with the time price
    psi(v_price) = v^2 R'(v), reaches 0 (braking starts): Pontryagin's condition on level track, solved
    numerically here (scipy) against the closed form W = lambda V / (lambda + V R(V))."""
    from scipy.integrate import solve_ivp

    from fastrail.kernels.coasting import drop_brake_speed
    from fastrail.testing.twin import train_model
    from fastrail.testing.twin_braking import drop_brake_speed_m_s

    vehicle = VEHICLES["simple"]
    a, b, c, meff = 1500.0, 30.0, 5.0, 1.06 * 80000.0
    lam = v_price ** 2 * (b + 2.0 * c * v_price)

    def rhs(_x, y):
        v, q = y  # q = p / m_eff: traction pays when 1 + q / v < 0, braking when q > 0 (no regeneration)
        r, dr = a + b * v + c * v * v, b + 2.0 * c * v
        return [-r / (meff * v), (q * (dr / v - r / v ** 2) + lam / v ** 2) / meff]

    def braking_starts(_x, y):
        return y[1]

    braking_starts.terminal = True
    sol = solve_ivp(rhs, (0.0, 1e5), [v_hold, -v_hold], events=braking_starts, rtol=1e-11, atol=1e-11)
    w_numeric = sol.y_events[0][0][0]
    assert drop_brake_speed(v_price, v_hold, a, b, c) == pytest.approx(w_numeric, rel=1e-7)
    assert drop_brake_speed_m_s(v_price, v_hold, train_model(vehicle)) == pytest.approx(w_numeric, rel=1e-7)


def test_a_drops_coasting_curve_ends_on_its_braking_curve():
    """At a high time price the drop's coasting curve ends at the node of its braking curve at the coast-to-
    brake speed; at a low one at the drop itself; the run stays within the limits and stops on the station."""
    from fastrail.kernels.braking import LAW_STEP
    from fastrail.kernels.coasting import drop_brake_speed

    vehicle = VEHICLES["simple"]
    sec = DROP.sections[0]
    veh = pack_vehicle(vehicle)
    psec = packed_section(sec, vehicle, "eco")
    n = max_steps_for(sec)
    h = psec.curve_law[LAW_STEP]
    for p_va in (0.6, 1.5):
        rec = np.zeros((L.NREC, n))
        r = simulate(veh, psec, sec.length_m, p_va, 4500.0, 1.0, 0.0, 0.5, n, rec)
        assert r.status == 0
        v_hold = min(p_va, 1.0) * vehicle.speed_max_m_s
        w = drop_brake_speed(p_va * vehicle.speed_max_m_s, min(v_hold, 120 * KMH), 1500.0, 30.0, 5.0)
        x_end, v_end = psec.coast_x_m[0], psec.coast_v_m_s[0]
        if w <= 80 * KMH:
            assert (x_end, v_end) == (2500.0, 80 * KMH)
        else:
            k = int(round((2500.0 - x_end) / h))
            off = int(psec.curve_offset[0])
            # the first node at or above W (a grid node: the coasting curve ends exactly on the braking curve)
            assert v_end == np.sqrt(psec.curve_w[off + k])
            assert psec.curve_w[off + k - 1] < w * w <= psec.curve_w[off + k]
        tr_v, tr_s = rec[L.REC_V, :r.steps], rec[L.REC_S, :r.steps]
        assert np.all(tr_v <= limit_at(sec, tr_s) + 1e-6)
        assert r.s_end_m == pytest.approx(sec.length_m, abs=1e-6)
