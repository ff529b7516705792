"""Analytic and optimal-control checks on the simple vehicle, level track."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import fastrail
from conftest import line, simple_vehicle
from fastrail.kernels.codes import BRAKE, COAST


def closed_form_min_time(veh, length):
    """Constant force F, resistance A + C v^2, level: accelerate to the peak V, brake at b.

    m_e v dv/ds = F - A - C v^2 gives s_acc(V) = m_e/(2C) ln((F-A)/(F-A-C V^2)) and
    t_acc(V) = m_e/sqrt((F-A) C) atanh(V sqrt(C/(F-A))); braking at b: V^2/(2b) and V/b.
    """
    me = veh.rot_factor * veh.mass_kg
    f, c, b = veh.force_max_n - veh.davis_a_n, veh.davis_c_n_s2_m2, veh.brake_decel_m_s2

    def s_acc(v):
        return me / (2 * c) * math.log(f / (f - c * v * v))

    v_peak = brentq(lambda v: s_acc(v) + v * v / (2 * b) - length, 1e-6, math.sqrt(f / c) * (1 - 1e-12))
    t = me / math.sqrt(f * c) * math.atanh(v_peak * math.sqrt(c / f)) + v_peak / b
    return t, v_peak


@pytest.mark.parametrize("length", [400.0, 1200.0, 3000.0])
def test_minimum_time_run_matches_closed_form(length):
    # power cap out of reach, no speed limit reached: the run is pure constant-force acceleration
    veh = simple_vehicle(davis_b_n_s_m=0.0, power_max_w=1e12, speed_max_m_s=140.0, force_max_n=60000.0)
    trk = line(length, 500.0)
    res = fastrail.time_optimal(veh, trk, method="paper").sections[0]
    t_exact, v_peak = closed_form_min_time(veh, length)
    # explicit Euler in speed with 1 s steps: the resistance lags by half a step on average, a
    # relative time error of order dt * (dR/dv) / m_e ~ 1e-4 here; 1e-3 leaves room, not slack
    assert res.time_s == pytest.approx(t_exact, rel=1e-3)
    assert res.trajectory.v_m_s.max() == pytest.approx(v_peak, rel=2e-2)


def coast_to_brake_speed(res, veh, length):
    """Speed U where coasting meets the braking curve, solved inside the step it happens in."""
    tr = res.trajectory
    first_brake = int(np.argmax(tr.regime == BRAKE))
    k = first_brake - 1
    assert tr.regime[k] == COAST
    me = veh.rot_factor * veh.mass_kg
    s, v = tr.s_m[k], tr.v_m_s[k]
    a = -tr.resistance_force_n[k] / me
    b = veh.brake_decel_m_s2
    # (v + a t)^2 = 2 b (L - s - v t - a t^2 / 2)
    c0 = 2 * b * (length - s) - v * v
    c1 = c0 / (a + b)
    tau = c1 / (v + math.sqrt(v * v + a * c1))
    assert 0.0 <= tau <= 1.0
    return v + a * tau


@pytest.mark.parametrize("length,reserve", [(12000.0, 0.10), (20000.0, 0.05)])
def test_optimal_coast_to_brake_speed(length, reserve):
    """Howlett / Albrecht: with an optimal hold speed V and no regeneration, the braking speed U
    satisfies R(V) + psi(V)/V = psi(V)/U, psi(v) = v^2 R'(v), i.e. U = V^2 R'(V)/(R(V) + V R'(V)).

    The relation holds where the optimum has a hold phase at a free (unconstrained) speed; the
    cases are long enough for that, which the test checks first.
    """
    veh = simple_vehicle(regen_fraction=0.0, power_max_w=2e6, speed_max_m_s=60.0)
    trk = line(length, 250.0)
    settings = fastrail.SearchSettings(p_tol=1e-6, method="paper")
    res = fastrail.optimise(veh, trk, reserve=reserve, n_jobs=1, settings=settings).sections[0]
    v_hold = res.p_va * veh.speed_max_m_s
    # interior optimum: not the speed cap (p_va = 1) to the golden section's resolution. At 5 % the
    # optimal hold is 59.9 m/s of 60 (p_va 0.9989-0.9991 by the search's roots): a fixed 0.999 would
    # decide on the last digits of the cruise-end roots, not on the optimum
    assert res.p_va < 1.0 - 100 * settings.p_tol
    assert np.sum(res.trajectory.regime == fastrail.kernels.codes.CRUISE) >= 20  # a real hold phase
    A, B, C = veh.davis_a_n, veh.davis_b_n_s_m, veh.davis_c_n_s2_m2
    u_theory = v_hold**2 * (B + 2 * C * v_hold) / (A + 2 * B * v_hold + 3 * C * v_hold**2)
    u_model = coast_to_brake_speed(res, veh, length)
    # 1 s steps discretise hold and coast, and the optimum in p_va is flat
    assert u_model == pytest.approx(u_theory, rel=0.02)


def test_energy_falls_and_is_convex_in_the_reserve():
    veh = simple_vehicle(regen_fraction=0.0)
    trk = fastrail.Track(stations_m=[0.0, 2500.0, 6000.0], speed_limits=[(0.0, 6000.0, 33.0)],
                         return_journey=False)
    reserves = np.array([0.02, 0.05, 0.10, 0.15, 0.20, 0.30, 0.40])
    energy = np.array([fastrail.optimise(veh, trk, reserve=r, n_jobs=1, method="paper").energy_kwh for r in reserves])
    slopes = np.diff(energy) / np.diff(reserves)
    assert np.all(slopes < 0.0), energy
    assert np.all(np.diff(slopes) > 0.0), slopes
