"""Hardening: bounds-checked kernels, determinism across JIT caches, numerical edge cases."""

import dataclasses
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

import fastrail
from conftest import line
from fastrail.track import KMH
from fastrail.vehicles.components import RPM
from invariants import check_section

ROOT = Path(__file__).resolve().parents[1]

_FINGERPRINT = """
import fastrail
v = fastrail.load_vehicle("vt642"); t = fastrail.load_track("maintalbahn")
o = fastrail.optimise(v, t, n_jobs=1, method="paper")
print(" ".join(float(s.fuel_kg).hex() + ":" + float(s.time_s).hex() for s in o.sections))
"""


def test_fresh_and_cached_jit_give_identical_bits(vt642, maintalbahn, optimised_journey):
    here = " ".join(float(s.fuel_kg).hex() + ":" + float(s.time_s).hex() for s in optimised_journey.sections)
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}  # a fresh cache: everything compiles again
        out = subprocess.run([sys.executable, "-c", _FINGERPRINT], env=env, capture_output=True, text=True,
                             timeout=900, check=True)
    assert out.stdout.split() == here.split()


def test_suite_passes_with_bounds_checking():
    """The kernels compiled with bounds checking run the invariant and random-line tests clean."""
    env = {**os.environ, "FASTRAIL_BOUNDSCHECK": "1"}
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                          "tests/test_invariants.py", "tests/test_random_lines.py", "tests/test_hybrid.py::test_hybrid_on_graded_line_and_evaluate_section"],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=1800)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "passed" in out.stdout


def test_limit_change_at_a_station_and_stop_on_a_gradient(vt642):
    trk = fastrail.Track(stations_m=[0.0, 3000.0, 6500.0],
                         speed_limits=[(0.0, 3000.0, 90 * KMH), (3000.0, 6500.0, 50 * KMH)],
                         gradients=[(2500.0, 3500.0, 0.02), (6000.0, 6500.0, -0.015)], return_journey=True)
    fast = fastrail.time_optimal(vt642, trk, method="paper")
    opt = fastrail.optimise(vt642, trk, reserve=0.1, n_jobs=1, method="paper")
    for sec, f, o in zip(trk.sections, fast.sections, opt.sections):
        check_section(vt642, sec, f)
        check_section(vt642, sec, o, target=1.1 * f.time_s)


def test_gearbox_torque_limit_active_all_the_way(vt642):
    weak = vt642.replace(gearbox=dataclasses.replace(vt642.gearbox, input_torque_max_nm=500.0))
    trk = line(4000.0, 100.0)
    res = fastrail.time_optimal(weak, trk, method="paper").sections[0]
    check_section(weak, trk.sections[0], res)
    tr = res.trajectory
    e = weak.engine
    p_e = tr.engine_torque_nm * tr.engine_speed_rad_s
    # the gearbox input: the engine's torque less the auxiliaries, through clutch C
    t_in = weak.clutch_efficiency * ((1 - e.aux_cooling_share) * p_e - e.aux_const_w) / tr.engine_speed_rad_s
    accel = (tr.regime == fastrail.kernels.codes.ACCEL) & (tr.v_m_s > 8.0)
    assert accel.sum() > 20
    np.testing.assert_allclose(t_in[accel], 500.0, rtol=1e-4)  # the limit binds throughout


def test_reserve_zero_and_hundred_percent(vt642):
    trk = line(5000.0, 110.0)
    fast = fastrail.time_optimal(vt642, trk, method="paper").sections[0]
    for reserve in (0.0, 1.0):
        o = fastrail.optimise(vt642, trk, reserve=reserve, n_jobs=1, method="paper").sections[0]
        check_section(vt642, trk.sections[0], o, target=(1 + reserve) * fast.time_s)
        assert o.fuel_kg <= fast.fuel_kg * (1 + 1e-9)


def test_converter_at_stall_on_the_first_step(vt642):
    res = fastrail.time_optimal(vt642, line(800.0, 60.0), method="paper").sections[0]
    tr = res.trajectory
    stall = vt642.converter.stall_speed_rpm * 2 * np.pi / 60
    # at rest the turbine stands and the engine runs near the converter's stall speed
    assert tr.gear[0] == 1 and tr.v_m_s[0] == 0.0
    assert 0.7 * stall < tr.engine_speed_rad_s[0] <= 1.05 * stall


# regressions of what the fuzzer found


def test_fuzz_regression_tiny_braking_deceleration_is_refused():
    from conftest import simple_vehicle

    # 1e-5 m/s^2 used to run into the step cap (a braking distance of hundreds of km)
    with __import__("pytest").raises(fastrail.FastrailError, match=r"brake_decel_m_s2 = 1e-05 is outside .*\[0.05, 5\]"):
        simple_vehicle(brake_decel_m_s2=1e-5)


def test_fuzz_regression_crawl_keeps_time_continuous_in_s_cr():
    """A 100 % reserve on a 13 km/h line: coasting fell to the crawl speed, re-accelerated to v_d
    and coasted again -- time jumped by tens of seconds between nearby s_cr and the bisection
    missed the target. Now the coast holds the crawl speed, and the target is met."""
    from conftest import simple_vehicle

    limits = [(0.0, 1.0, 2.78), (1.0, 3.0, 3.33), (3.0, 1806.0, 2.78), (1806.0, 57045.0, 3.61)]
    trk = fastrail.Track(stations_m=[0.0, 21218.7, 50424.0, 50524.0, 57045.0], speed_limits=limits,
                         gradients=[(18098.0, 18541.0, -0.015625), (18541.0, 18591.0, 0.03125)],
                         return_journey=False)
    veh = simple_vehicle()
    fast = fastrail.time_optimal(veh, trk, method="paper")
    opt = fastrail.optimise(veh, trk, reserve=1.0, n_jobs=1, method="paper")
    for sec, f, o in zip(trk.sections, fast.sections, opt.sections):
        check_section(veh, sec, o, target=2.0 * f.time_s)


def test_fuzz_regression_unrailway_vehicles_are_refused():
    """The fuzzer's 1 kg vehicle with 1.5 kN of rolling resistance (decelerating at 1400 m/s^2)
    broke the 1 s step; such vehicles are now refused with the field and its range."""
    from conftest import simple_vehicle

    for kw, match in (({"mass_kg": 1.0}, r"mass_kg = 1 is outside the allowed range \[1000, 1e\+08\]"),
                      ({"force_max_n": 1e6}, r"force_max_n = 1e\+06 is outside the allowed range \(0, 400000\]"),
                      ({"davis_a_n": 5e4}, r"davis_a_n = 50000 is outside the allowed range \[0, 39240\]")):
        with __import__("pytest").raises(fastrail.FastrailError, match=match):
            simple_vehicle(**kw)


def test_fuzz_regression_denormal_efficiency_is_refused(vt642):
    """An indicated efficiency of 2e-311 (inside the old (0, 1]) overflowed the fuel to inf."""
    with __import__("pytest").raises(fastrail.FastrailError,
                                     match=r"engine.indicated_efficiency = 2.22507e-311 is outside .*\[0.1, 0.7\]"):
        dataclasses.replace(vt642.engine, indicated_efficiency=2.225073858507e-311)


def test_fuzz_regression_converter_at_idle_never_exceeds_full_load(vt642):
    """Auxiliaries of 40 kW per engine pull the converter's full-load point below idle: the engine
    is lifted to idle, and the max-torque table must then give exactly what the engine has there
    (it gave 0.16 % more: torque ratio at idle speed instead of at the converter's natural point)."""
    veh = vt642.replace(engine=dataclasses.replace(vt642.engine, aux_const_w=40060.0))
    trk = fastrail.Track(stations_m=[0.0, 500.0, 1000.0], speed_limits=[(0.0, 1000.0, 10 * KMH)],
                         return_journey=False)
    for journey in (fastrail.time_optimal(veh, trk, method="paper"), fastrail.optimise(veh, trk, reserve=0.05, n_jobs=1, method="paper")):
        for sec, res in zip(trk.sections, journey.sections):
            check_section(veh, sec, res)
            tr = res.trajectory
            assert tr.engine_speed_rad_s.min() == pytest.approx(veh.engine.idle_speed_rpm * RPM)  # clamp reached
