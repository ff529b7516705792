"""Bad input gets a clear error naming the field and the allowed range -- never a crash or NaN."""

import dataclasses
import math

import pytest

import fastrail
from conftest import line, simple_vehicle
from fastrail import FastrailError, InfeasibleError
from fastrail.track import KMH


def raises(match, fn, *args, **kw):
    with pytest.raises(FastrailError, match=match):
        fn(*args, **kw)


def test_track_lengths_and_order():
    lim = [(0.0, 1000.0, 20.0)]
    raises(r"stations_m must be strictly increasing", fastrail.Track, [0.0, 0.0], lim)
    raises(r"stations_m must be strictly increasing", fastrail.Track, [0.0, 1000.0, 500.0], lim)
    raises(r"stations_m must be a list of at least 2", fastrail.Track, [0.0], lim)
    raises(r"end_m = 0 must be greater than start_m = 0", fastrail.Track, [0.0, 1000.0],
           [(0.0, 0.0, 20.0), (0.0, 1000.0, 20.0)])


def test_speed_limits():
    raises(r"speed_limits\[0\]\.value = 0 is outside the allowed range \(0, 150\]",
           fastrail.Track, [0.0, 1000.0], [(0.0, 1000.0, 0.0)])
    raises(r"speed_limits\[0\]\.value = -5", fastrail.Track, [0.0, 1000.0], [(0.0, 1000.0, -5.0)])
    raises(r"speed_limits must cover the line from 0 to 1000 m", fastrail.Track, [0.0, 1000.0],
           [(0.0, 900.0, 20.0)])
    raises(r"speed_limits has a gap between 400 and 500 m", fastrail.Track, [0.0, 1000.0],
           [(0.0, 400.0, 20.0), (500.0, 1000.0, 20.0)])
    raises(r"speed_limits has a overlap|speed_limits has an overlap|overlap", fastrail.Track, [0.0, 1000.0],
           [(0.0, 600.0, 20.0), (500.0, 1000.0, 20.0)])


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_values_are_refused(bad, vt642):
    raises(r"stations_m\[1\] must be finite", fastrail.Track, [0.0, bad], [(0.0, 1000.0, 20.0)])
    raises(r"speed_limits\[0\]\.value must be finite", fastrail.Track, [0.0, 1000.0], [(0.0, 1000.0, bad)])
    raises(r"gradients\[0\]\.value must be finite", fastrail.Track, [0.0, 1000.0], [(0.0, 1000.0, 20.0)],
           gradients=[(0.0, 500.0, bad)])
    raises(r"dwell_s must be finite", fastrail.Track, [0.0, 1000.0], [(0.0, 1000.0, 20.0)], dwell_s=bad)
    raises(r"mass_kg must be finite", vt642.replace, mass_kg=bad)
    raises(r"mass_kg must be finite", simple_vehicle, mass_kg=bad)
    raises(r"efficiency must be finite", simple_vehicle, efficiency=bad)
    raises(r"engine.aux_const_w must be finite", dataclasses.replace, vt642.engine, aux_const_w=bad)
    trk = line(1000.0)
    raises(r"reserve must be finite", fastrail.optimise, vt642, trk, reserve=bad)
    raises(r"p_va must be finite", fastrail.evaluate_section, vt642, trk, 0, bad)
    raises(r"target_time_s must be finite", fastrail.evaluate_section, vt642, trk, 0, 0.5, target_time_s=bad)


def test_vehicle_ranges(vt642):
    raises(r"efficiency = 1.5 is outside the allowed range \[0.01, 1\]", simple_vehicle, efficiency=1.5)
    raises(r"efficiency = 0 is outside", simple_vehicle, efficiency=0.0)
    raises(r"mass_kg = -1 is outside the allowed range", simple_vehicle, mass_kg=-1.0)
    raises(r"force_max_n = 0 is outside the allowed range \(0, 400000\]", simple_vehicle, force_max_n=0.0)
    raises(r"davis_a_n = 50000 is outside the allowed range \[0, 39240\]", simple_vehicle, davis_a_n=50000.0)
    raises(r"brake_decel_m_s2 = 0 is outside", vt642.replace, brake_decel_m_s2=0.0)
    raises(r"n_units must be an integer", vt642.replace, n_units=1.5)
    raises(r"speed_max_m_s = 50 needs \d+ rpm in top gear", vt642.replace, speed_max_m_s=50.0)


def test_non_monotone_tables(vt642):
    e, g, c = vt642.engine, vt642.gearbox, vt642.converter
    raises(r"engine.full_load_speed_rpm must be strictly increasing", dataclasses.replace, e,
           full_load_speed_rpm=(600.0, 800.0, 700.0, 1200.0, 1500.0, 1800.0, 2100.0, 2200.0))
    raises(r"gearbox.ratios must decrease", dataclasses.replace, g, ratios=(3.43, 2.01, 2.5, 1.0, 0.83, 0.59))
    raises(r"converter.speed_ratio must be strictly increasing", dataclasses.replace, c,
           speed_ratio=(0.0, 0.2, 0.1, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.89, 1.0))
    raises(r"converter.torque_ratio must not increase", dataclasses.replace, c,
           torque_ratio=(1.93, 1.95, 1.80, 1.71, 1.58, 1.43, 1.35, 1.23, 1.12, 1.05, 1.0, 1.0))
    raises(r"gearbox shift schedule hunts between gears 1 and 2", dataclasses.replace, g,
           downshift_rpm=(1100.0, 1200.0))
    raises(r"engine.full_load_torque_nm and engine.full_load_speed_rpm|must have the same length",
           dataclasses.replace, e, full_load_torque_nm=(700.0, 950.0))


def test_gradient_too_steep_names_the_gradient(vt642):
    weak = vt642.replace(adhesion_coefficient=0.05)  # 25.9 kN at the rail: about 28 permille at most
    trk = line(3000.0, gradients=[(1000.0, 2000.0, 0.05)])
    with pytest.raises(InfeasibleError, match=r"uphill of 50.0 permille from 1000 m is too steep.*below 2\d\.\d"):
        fastrail.time_optimal(weak, trk, method="paper")
    with pytest.raises(InfeasibleError, match=r"too steep"):
        fastrail.optimise(weak, trk, method="paper")
    raises(r"gradients\[0\]\.value = 0.2 is outside the allowed range \[-0.1, 0.1\]", line, 3000.0,
           gradients=[(1000.0, 2000.0, 0.2)])


def test_reserve_target_index_pva_ranges(vt642):
    trk = line(2000.0)
    raises(r"reserve = -0.1 is outside the allowed range \[0, 10\]", fastrail.optimise, vt642, trk, reserve=-0.1)
    raises(r"index = 1 is outside the allowed range \[0, 0\]", fastrail.evaluate_section, vt642, trk, 1, 0.5)
    raises(r"p_va = 0 is outside the allowed range \(0, 1\]", fastrail.evaluate_section, vt642, trk, 0, 0.0,
           method="paper")
    raises(r"p_va = 1.2 is outside", fastrail.evaluate_section, vt642, trk, 0, 1.2, method="paper")
    # the eco family's searches reach p_va = 2 (its time price; the hold speed stays the top speed)
    raises(r"p_va = 0 is outside the allowed range \(0, 2\]", fastrail.evaluate_section, vt642, trk, 0, 0.0)
    raises(r"p_va = 2.5 is outside", fastrail.evaluate_section, vt642, trk, 0, 2.5)
    raises(r"n_jobs = 0 is outside", fastrail.optimise, vt642, trk, n_jobs=0)
    raises(r"q = 0 is outside the allowed range \(0, 1\]", fastrail.evaluate_section, vt642, trk, 0, 0.5, q=0.0)
    raises(r"x = 0.5: the boosting factor needs a hybrid vehicle", fastrail.evaluate_section, vt642, trk, 0, 0.5,
           x=0.5)
    fastest = fastrail.time_optimal(vt642, trk, method="paper").sections[0].time_s
    with pytest.raises(InfeasibleError, match=r"subsection 0 .*target_time_s = 50 s cannot be met.*takes \d+"):
        fastrail.evaluate_section(vt642, trk, 0, 1.0, target_time_s=50.0, method="paper")
    assert fastest > 50.0


def test_unknown_names_list_the_known_ones():
    raises(r"unknown vehicle 'vt999'; built-in vehicles: .*vt642", fastrail.load_vehicle, "vt999")
    raises(r"unknown track 'nowhere'; built-in tracks: maintalbahn", fastrail.load_track, "nowhere")


def test_files(tmp_path):
    raises(r"no such file", fastrail.load_vehicle, tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("kind = 'track'\n[line\nstations_m = [0, 1]\n")
    raises(r"bad.toml is not valid TOML", fastrail.load_track, bad)
    extra = tmp_path / "extra.toml"
    extra.write_text("kind = 'track'\n[line]\nstations_m = [0.0, 1000.0]\nspeed = 3\n"
                     "[speed_limits]\nforth_kmh = [[0.0, 1000.0, 80.0]]\n")
    raises(r"unknown key\(s\) speed in .*\[line\]; valid keys: dwell_s, names, return_journey, stations_m",
           fastrail.load_track, extra)
    veh = tmp_path / "veh.toml"
    veh.write_text("kind = 'simple'\n[vehicle]\nmass_kg = 1000.0\nwheels = 4\n")
    raises(r"unknown key\(s\) wheels", fastrail.load_vehicle, veh)
    ok = tmp_path / "ok.toml"
    ok.write_text("kind = 'track'\nname = 'mine'\n[line]\nstations_m = [0.0, 1000.0, 2500.0]\ndwell_s = 20.0\n"
                  "[speed_limits]\nforth_kmh = [[0.0, 2500.0, 80.0]]\ngradients = [[100.0, 900.0, 0.01]]\n")
    trk = fastrail.load_track(ok)
    assert trk.name == "mine" and len(trk.sections) == 4
    assert trk.sections[0].limit_v_m_s[0] == pytest.approx(80 * KMH)


def test_running_times(vt642):
    trk = fastrail.Track(stations_m=[0.0, 2000.0, 5000.0], speed_limits=[(0.0, 5000.0, 25.0)],
                         return_journey=False)
    raises(r"running_times_s needs one time per subsection \(2\), got 1", fastrail.optimise, vt642, trk,
           running_times_s=[200.0])
    with pytest.raises(InfeasibleError, match=r"subsection 1 .*running_times_s\[1\] = 100.00 s is below the minimum"):
        fastrail.optimise(vt642, trk, running_times_s=[300.0, 100.0], method="paper")
    raises(r"running_times_s\[0\] must be finite", fastrail.optimise, vt642, trk, running_times_s=[math.nan, 200.0])
    fast = fastrail.time_optimal(vt642, trk, method="paper")
    want = [1.2 * s.time_s for s in fast.sections]
    opt = fastrail.optimise(vt642, trk, running_times_s=want, n_jobs=1, method="paper")
    assert [abs(s.time_s - w) <= 0.1 for s, w in zip(opt.sections, want)] == [True, True]
