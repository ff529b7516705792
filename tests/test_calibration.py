"""The built-in VT642 against DB's FBS tractive-effort curve (issue 13, item 2; bench/calibrate.py step a).

The model's steady full-load effort (``fastrail.studies.full_load_effort``) within 3 % of the FBS at
40-120 km/h away from the FBS steps (+-3 km/h), except right after the 4-5 shift, and the ranges
where it is not close stated as measured, so that a change of data or kernel that moves them shows.
"""

from pathlib import Path

import numpy as np
import pytest

import fastrail
from fastrail.errors import FastrailError
from fastrail.kernels.codes import ACCEL
from fastrail.kernels.pack import pack_vehicle
from fastrail.studies.full_load_effort import full_load_effort_n
from fastrail.track import KMH

FBS_CSV = Path(__file__).parent / "data" / "fbs_db642_tractive_effort.csv"
STEPS_KMH = (37.0, 52.0, 71.0, 89.0)
# the FBS holds 19.4 kN flat from 71 to 80 km/h (the fact sheet's "19.4 @71-80") where the model's
# fifth gear follows the torque curve down from its 4-5 upshift at 72.5 km/h
AFTER_4_5_KMH = (75.0, 78.0)


def fbs():
    rows = [ln.split(",") for ln in FBS_CSV.read_text().splitlines() if ln[:1].isdigit()]
    return np.array([float(v) for v, _ in rows]), np.array([float(f) for _, f in rows])


@pytest.fixture(scope="module")
def deviation_pct():
    v, f = fbs()
    model, _ = full_load_effort_n(fastrail.load_vehicle("vt642"), v * KMH)
    return v, 100.0 * (model / f - 1.0)


def near_step(v):
    return np.any([np.abs(v - s) <= 3.0 for s in STEPS_KMH], axis=0)


def test_within_3_percent_at_40_120_kmh_away_from_the_steps(deviation_pct):
    v, dev = deviation_pct
    after = (v >= AFTER_4_5_KMH[0]) & (v <= AFTER_4_5_KMH[1])
    use = (v >= 40.0) & (v <= 120.0) & ~near_step(v) & ~after
    assert use.sum() == 55
    assert np.all(np.abs(dev[use]) < 3.0), dict(zip(v[use], np.round(dev[use], 2)))
    # the exception, as measured: 3.7-5.7 % above the flat FBS piece
    assert dev[after].min() == pytest.approx(3.7, abs=0.3) and dev[after].max() == pytest.approx(5.7, abs=0.3)


def test_converter_range_and_steps_as_measured(deviation_pct):
    v, dev = deviation_pct
    conv = (v >= 10.0) & (v <= 20.0)
    # the 94.4 kN adhesion cap holds to 14 km/h where FBS has fallen to 72.5 kN; no converter
    # setting within the fact sheet's ranges comes close (bench/calibrate.py step a3)
    assert dev[conv].min() == pytest.approx(18.0, abs=0.5) and dev[conv].max() == pytest.approx(32.7, abs=0.5)
    # 20-40 km/h: FBS smooth (converter-like), the model in first then second gear
    mid = (v > 20.0) & (v < 40.0) & ~near_step(v)
    assert dev[mid].min() == pytest.approx(-9.8, abs=0.5) and dev[mid].max() == pytest.approx(29.6, abs=0.5)
    # standstill: both at the adhesion limit
    assert abs(dev[0]) < 0.1


def test_full_load_effort_is_the_kernel_traction_limit_in_a_full_load_run():
    # a flat straight run at full traction: the recorded force is the lower of the function's at the
    # step-start speed and at the step's farthest mean speed v + a0 / 2 (kernels.section: the engine
    # point is booked at the mean speed), wherever the comfort limit does not bind and the gear held
    # is the function's at both (the kernel shifts on the previous step's speed, up to one step later)
    veh = fastrail.load_vehicle("vt642").replace(accel_max_m_s2=5.0)
    track = fastrail.Track(stations_m=[0.0, 12000.0], speed_limits=[(0.0, 12000.0, 120 * KMH)],
                           return_journey=False)
    rec = fastrail.time_optimal(veh, track, method="paper").sections[0].trajectory
    # a row's speed is its step's start speed; the last steps before 120 km/h meet the limit with
    # less than full force (and no event cuts a step on this line: one phase per step)
    accel = (rec.regime == ACCEL) & (rec.v_m_s > 1.0) & (rec.v_m_s < 115 * KMH) & (rec.dt_s == 1.0)
    v0 = rec.v_m_s[accel]
    force0, gear0 = full_load_effort_n(veh, v0)
    body = pack_vehicle(veh).body
    resistance = body.res_const_n + body.res_linear_n_s_m * v0 + body.res_quad_n_s2_m2 * v0 * v0
    v_far = v0 + 0.5 * (force0 - resistance) / (body.rot_factor * body.mass_kg)
    force_far, gear_far = full_load_effort_n(veh, v_far)
    # the converter state is the step start's: compare only where both points share it
    lockup = pack_vehicle(veh).transmission.lockup_turbine_speed_rad_s
    kw = pack_vehicle(veh).gear_turbine_speed
    same_state = (kw[0] * v0 < lockup) == (kw[0] * v_far < lockup)
    same = (gear0 == rec.gear[accel] - 1) & (gear_far == gear0) & same_state  # the record's gears count from 1
    assert accel.sum() > 100 and same.mean() > 0.85
    expected = np.minimum(force0, force_far)
    np.testing.assert_allclose(rec.traction_force_n[accel][same], expected[same], rtol=1e-9)
    # and the mean-speed point binds somewhere: in the converter and above the torque peak the
    # full-load force falls with speed
    assert np.mean(force_far[same] < force0[same]) > 0.5


def test_refuses_other_kinds_and_bad_speeds():
    with pytest.raises(FastrailError, match="kind"):
        full_load_effort_n(fastrail.load_vehicle("mireo-2"), 10.0)
    with pytest.raises(FastrailError, match="v_m_s"):
        full_load_effort_n(fastrail.load_vehicle("vt642"), -1.0)
