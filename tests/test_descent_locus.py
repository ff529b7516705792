"""The eco family's coasting points ahead of a steep descent (``kernels.coasting.build_descent_locus``).

Every point of a descent's locus is where a coast that meets Pontryagin's conditions at the family's
time price starts: there the adjoint eta is 1, and along the coast d(eta)/dx = (eta psi(v) - lambda) /
(k1 m v^3), psi(v) = v^2 R'(v), lambda = psi(p_va v_max). Checked here against an independent
integration (scipy's ``solve_ivp``, tight tolerances) of the coast from the locus' own points: a coast
that reaches the limit on the descent has eta = 0 there (the brake takes over), one that leaves the
foot below the limit has eta = 1 where it is back at the hold speed. And the locus falls along s (a
faster train coasts earlier), lies at or below the speed the train may run, and the twin's is the
kernel's.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fastrail
from fastrail.kernels import layout as L
from fastrail.kernels.pack import max_steps_for, pack_vehicle
from fastrail.kernels.pack_braking import packed_section
from fastrail.kernels.section import NO_COAST, simulate
from fastrail.testing import twin
from fastrail.track import KMH
from fastrail.vehicles.components import GRAVITY_M_S2

from conftest import simple_vehicle

VEHICLE = simple_vehicle()
# a 2.5 % descent under 100 km/h (the train reaches the limit on it) and a dip (2 % down, 2 % up): at a
# low time price (p_va 0.6, a hold at 86 km/h) the train holds to their top (no coast ahead meets the
# conditions: the hold speed is left behind before eta reaches 1)
DESCENT = fastrail.Track(stations_m=[0.0, 8000.0], speed_limits=[(0, 8000, 100 * KMH)],
                         gradients=[(2000, 5000, -0.025)], return_journey=False)
DIP = fastrail.Track(stations_m=[0.0, 6000.0], speed_limits=[(0, 6000, 100 * KMH)],
                     gradients=[(1500, 3000, -0.02), (3000, 4500, 0.02)], return_journey=False)
# a short 1.2 % descent (steep at the limit) with level track after it: a train holding 86 km/h that
# coasts ahead leaves it below the limit and rolls on until it is back at its hold speed
SHORT = fastrail.Track(stations_m=[0.0, 8000.0], speed_limits=[(0, 8000, 100 * KMH)],
                       gradients=[(3000, 4000, -0.012)], return_journey=False)
# the eta the coasts end with, against the exact condition: the shoot's 32 m midpoint steps and the
# locus' linear interpolation between its 16 trial coasts (measured: within 0.0024 at 25 points of each
# case below)
ETA_TOL = 0.01


def locus_of(track, p_va):
    """(section, packed section, foot index, locus x [m], locus v [m/s]) after one eco run at ``p_va``."""
    sec = track.sections[0]
    psec = packed_section(sec, VEHICLE, "eco")
    r = simulate(pack_vehicle(VEHICLE), psec, sec.length_m, p_va, NO_COAST, 1.0, 0.0, 0.5, max_steps_for(sec),
                 np.zeros((L.NREC, 0)))
    assert r.status == 0
    j = int(np.flatnonzero(psec.coast_foot[:-1] == 1.0)[0])
    n, off, h = int(psec.coast_nodes[j]), int(psec.coast_offset[j]), float(psec.curve_law[0])
    x = psec.coast_x_m[j] - h * np.arange(n)
    return sec, psec, j, x, np.sqrt(psec.coast_w[off:off + n])


def coast_end(sec, x0, v0, p_va, v_limit, v_hold):
    """Integrate a coast from (x0, v0) with eta = 1: ("limit", eta) where it reaches ``v_limit``, or
    ("hold", eta) where, past the foot, it is back at ``v_hold``."""
    m = VEHICLE.mass_kg
    meff = m * VEHICLE.rot_factor
    a_n, b_n, c_n = VEHICLE.davis_a_n, VEHICLE.davis_b_n_s_m, VEHICLE.davis_c_n_s2_m2
    v_price = p_va * VEHICLE.speed_max_m_s
    lam = v_price ** 2 * (b_n + 2.0 * c_n * v_price)
    grade_x = list(sec.grade_x_m) + [sec.length_m]

    def rhs(x, y, g):
        w, eta = y
        v = np.sqrt(max(w, 1e-9))
        cos_g = 1.0 / np.sqrt(1.0 + g * g)
        accel = -(a_n * cos_g + b_n * v + c_n * v * v + m * GRAVITY_M_S2 * g * cos_g) / meff
        psi = v * v * (b_n + 2.0 * c_n * v)
        return [2.0 * accel, (eta * psi - lam) / (meff * v ** 3)]

    def at_limit(x, y, g):
        return y[0] - v_limit ** 2
    at_limit.terminal, at_limit.direction = True, 1.0

    def at_hold(x, y, g):
        return y[0] - v_hold ** 2
    at_hold.terminal, at_hold.direction = True, -1.0

    y, x, was_fast = [v0 * v0, 1.0], x0, False
    for i, g in enumerate(sec.grade):
        lo, hi = max(grade_x[i], x), grade_x[i + 1]
        if hi <= x:
            continue
        events = [at_limit] + ([at_hold] if was_fast else [])
        sol = solve_ivp(rhs, (lo, hi), y, args=(float(g),), events=events, rtol=1e-10, atol=1e-10, max_step=5.0)
        if sol.t_events[0].size:
            return "limit", sol.y_events[0][0][1]
        if len(events) == 2 and sol.t_events[1].size:
            return "hold", sol.y_events[1][0][1]
        y, x = sol.y[:, -1], hi
        was_fast = was_fast or y[0] > v_hold ** 2
    raise AssertionError("the coast neither reaches the limit nor the hold speed")


@pytest.mark.parametrize("track, p_va, kind", [(DESCENT, 1.0, "limit"), (DESCENT, 1.6, "limit"), (DIP, 1.2, "limit"),
                                               (SHORT, 0.6, "hold")],
                         ids=["descent", "descent-dearer-time", "dip", "short-descent-below-the-limit"])
def test_every_locus_point_starts_a_coast_that_meets_the_conditions(track, p_va, kind):
    sec, psec, j, x, v = locus_of(track, p_va)
    assert x.size > 100, x.size  # a locus of its own, not the fallback
    v_limit = float(psec.target_v_m_s[j])
    v_hold = min(p_va, 1.0) * VEHICLE.speed_max_m_s
    kinds = []
    for k in np.linspace(0, x.size - 1, 7).astype(int):
        end, eta = coast_end(sec, x[k], v[k], p_va, v_limit, min(v_hold, 100 * KMH))
        kinds.append(end)
        assert abs(eta - (0.0 if end == "limit" else 1.0)) < ETA_TOL, (k, x[k], v[k], end, eta)
    assert kind in kinds, kinds


@pytest.mark.parametrize("track, p_va", [(DESCENT, 1.0), (DESCENT, 1.6), (DIP, 1.2), (SHORT, 0.6)])
def test_the_locus_falls_along_s_below_the_speed_the_train_may_run(track, p_va):
    sec, psec, j, x, v = locus_of(track, p_va)
    assert np.all(np.diff(v) >= 0.0)  # backward from its end it rises: a faster train coasts earlier
    assert np.all(v <= min(p_va, 1.0) * VEHICLE.speed_max_m_s + 1e-9)
    assert np.all(v <= 100 * KMH + 1e-9)


@pytest.mark.parametrize("track, p_va", [(DESCENT, 1.0), (DIP, 1.2), (SHORT, 0.6)])
def test_the_twins_locus_is_the_kernels(track, p_va):
    sec, psec, j, x, v = locus_of(track, p_va)
    run_ = twin.Run(VEHICLE, sec, p_va, NO_COAST, 1.0, 0.0, None, "eco")
    t_w = np.asarray(run_.coast.curves[j])
    assert run_.coast.end_x[j] == pytest.approx(psec.coast_x_m[j], rel=1e-12)
    np.testing.assert_allclose(np.sqrt(t_w), v, rtol=1e-12)
