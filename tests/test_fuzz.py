"""Property-based fuzzing of the whole pipeline (hypothesis).

Generated lines (stations, lengths 100 m - 30 km, limits 10-160 km/h in many pieces, gradients
-40 to +40 permille, dwell 0-300 s) and vehicles (within and just outside their valid ranges) go
through loading, time-optimal, optimise, evaluate_section and the HDF5 round trip. Every case ends
in a result that satisfies the invariants or in a FastrailError naming the field -- never a hang
(a wall-clock guard per case), a crash, NaN, or any other exception.

Profiles: ``FASTRAIL_FUZZ=ci`` (default, a few dozen cases) and ``FASTRAIL_FUZZ=long`` (nightly).
"""

import dataclasses
import math
import os
import signal

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fastrail
from fastrail import FastrailError
from fastrail.solve.journey import slowest_time
from conftest import simple_vehicle
from invariants import check_section

settings.register_profile("ci", max_examples=25, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=1500, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("FASTRAIL_FUZZ", "ci"))
MAX_STATIONS = 30 if os.environ.get("FASTRAIL_FUZZ") == "long" else 5
GUARD_S = 120  # wall-clock guard per case


class Hang(Exception):
    pass


def _alarm(signum, frame):
    raise Hang("a fuzz case exceeded its wall-clock guard")


@pytest.fixture(autouse=True)
def guard():
    old = signal.signal(signal.SIGALRM, _alarm)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@st.composite
def lines(draw):
    # a line of one station (an error) only now and then: the rest reach the solvers
    n = 1 if draw(st.integers(0, 19)) == 19 else draw(st.integers(2, MAX_STATIONS))
    gaps = draw(st.lists(st.floats(100.0, 30000.0), min_size=max(n - 1, 0), max_size=max(n - 1, 0)))
    stations = [0.0] + list(np.cumsum(gaps))
    end = stations[-1]
    n_pieces = draw(st.integers(1, 12))
    cuts = sorted(draw(st.lists(st.floats(0.0, max(end, 1.0)), min_size=n_pieces - 1, max_size=n_pieces - 1)))
    edges = sorted(set([0.0, *[c for c in cuts if 0.0 < c < end], end]))
    limits = [(a, b, draw(st.floats(10.0, 160.0)) / 3.6) for a, b in zip(edges[:-1], edges[1:]) if b > a]
    grads = []
    pos = 0.0
    for _ in range(draw(st.integers(0, 6))):
        a = pos + draw(st.floats(0.0, max(end, 1.0) / 3))
        b = a + draw(st.floats(50.0, 8000.0))
        if b > end:
            break
        grads.append((a, b, draw(st.floats(-0.04, 0.04))))
        pos = b
    dwell = draw(st.floats(0.0, 300.0))
    return dict(stations_m=stations, speed_limits=limits or [(0.0, max(end, 1.0), 20.0)], gradients=grads,
                dwell_s=dwell, return_journey=draw(st.booleans()))


def _mostly(draw, valid, invalid):
    """A value from ``valid``, one time in ten from ``invalid`` (just outside the range)."""
    # the rare branch on the larger integer: hypothesis starts from (and shrinks towards) small draws
    return draw(invalid) if draw(st.integers(0, 9)) == 9 else draw(valid)


@st.composite
def tractive_effort_vehicles(draw):
    """A tractive-effort vehicle: a falling F(v) curve of 2-8 points, one of the resistance laws;
    each field now and then out of range (a speed order reversed, a negative effort or mass, an
    efficiency above one)."""
    n = draw(st.integers(2, 8))
    speeds = [0.0] + sorted(draw(st.lists(st.floats(1.0, 60.0), min_size=n - 1, max_size=n - 1, unique=True)))
    if draw(st.integers(0, 9)) == 9:
        speeds = speeds[::-1]
    f0 = _mostly(draw, st.floats(2e4, 3e5), st.floats(-1e3, 0.0))
    efforts = [f0 / (1.0 + 0.2 * v) for v in speeds]
    law = draw(st.sampled_from(["davis", "strahl", "wende"]))
    if law == "davis":
        resistance = fastrail.Davis(a_n=draw(st.floats(0.0, 5e3)), b_n_s_m=draw(st.floats(0.0, 100.0)),
                                    c_n_s2_m2=draw(st.floats(0.0, 15.0)))
    elif law == "strahl":
        resistance = fastrail.Strahl(f0_permille=draw(st.floats(0.0, 5.0)), f2_permille=draw(st.floats(0.0, 10.0)))
    else:
        resistance = fastrail.Wende(base_resistance_permille=draw(st.floats(0.0, 5.0)),
                                    rolling_resistance_permille=draw(st.floats(0.0, 3.0)),
                                    air_resistance_permille=draw(st.floats(0.0, 2.0)),
                                    traction_mass_share=draw(st.floats(0.2, 1.0)))
    fields = dict(mass_kg=_mostly(draw, st.floats(2e4, 2e5), st.floats(-10.0, 999.0)),
                  rot_factor=draw(st.floats(1.0, 1.2)), effort_curve=tuple(zip(speeds, efforts)),
                  brake_decel_m_s2=_mostly(draw, st.floats(0.2, 1.5), st.floats(-0.1, 0.0)),
                  resistance=resistance, efficiency=_mostly(draw, st.floats(0.3, 1.0), st.floats(1.0001, 1.5)),
                  regen_fraction=draw(st.floats(0.0, 1.0)), speed_max_m_s=draw(st.floats(5.0, 60.0)))
    return ("tractive-effort", None, fields, {}, {})


@st.composite
def vehicles(draw):
    """The VT642, a simple or a tractive-effort vehicle with some fields moved, now and then out
    of range."""
    kind = draw(st.sampled_from(["hydro", "simple", "tractive-effort"]))
    if kind == "tractive-effort":
        return draw(tractive_effort_vehicles())
    if kind == "hydro":
        base = fastrail.load_vehicle("vt642")
        changes = {}
        if draw(st.booleans()):
            changes["mass_kg"] = draw(st.floats(-1e4, 3e5))
        if draw(st.booleans()):
            changes["adhesion_coefficient"] = draw(st.floats(0.0, 0.4))
        if draw(st.booleans()):
            changes["speed_max_m_s"] = draw(st.floats(5.0, 50.0))
        engine = {}
        if draw(st.booleans()):
            engine["aux_const_w"] = draw(st.floats(-1e3, 7e4))
        if draw(st.booleans()):
            engine["indicated_efficiency"] = draw(st.floats(0.0, 1.2))
        gearbox = {}
        if draw(st.booleans()):
            k = draw(st.integers(1, 8))
            gearbox["ratios"] = tuple(sorted(draw(st.lists(st.floats(0.4, 5.0), min_size=k, max_size=k)),
                                             reverse=True))
            gearbox["efficiencies"] = (0.96,) * k
        return ("hydro", base, changes, engine, gearbox)
    fields = {}
    for name, lo, hi in (("mass_kg", -10.0, 3e5), ("force_max_n", 0.0, 3e5), ("power_max_w", 0.0, 3e6),
                         ("efficiency", 0.0, 1.1), ("regen_fraction", 0.0, 1.0), ("brake_decel_m_s2", 0.0, 1.5)):
        if draw(st.booleans()):
            fields[name] = draw(st.floats(lo, hi))
    return ("simple", None, fields, {}, {})


def build_vehicle(spec):
    kind, base, changes, engine, gearbox = spec
    if kind == "simple":
        return simple_vehicle(**changes)
    if kind == "tractive-effort":
        return fastrail.TractiveEffortVehicle(**changes)
    if engine:
        changes["engine"] = dataclasses.replace(base.engine, **engine)
    if gearbox:
        changes["gearbox"] = dataclasses.replace(base.gearbox, **gearbox)
    return base.replace(**changes)


def finite(x):
    return x is None or math.isfinite(x)


@pytest.mark.parametrize("method", ["paper", "eco"])
@given(line=lines(), vehicle=vehicles(), reserve=st.floats(0.0, 1.0), p_va=st.floats(0.05, 1.0))
def test_pipeline_never_crashes(tmp_path_factory, method, line, vehicle, reserve, p_va):
    signal.alarm(GUARD_S)
    try:
        try:
            trk = fastrail.Track(**line)
            veh = build_vehicle(vehicle)
        except FastrailError as exc:
            assert str(exc)  # a message, naming the field
            return
        try:
            fast = fastrail.time_optimal(veh, trk, method=method)
            opt = fastrail.optimise(veh, trk, reserve=reserve, n_jobs=1, method=method)
            one = fastrail.evaluate_section(veh, trk, 0, p_va, method=method)
        except FastrailError as exc:  # e.g. a gradient too steep for this vehicle
            # a search that failed inside is a planner bug, never a verdict on the input
            assert str(exc) and not isinstance(exc, fastrail.SimulationError), str(exc)
            return
        # the eco family runs on the braking curves, but may take the paper's own braking per subsection
        plans = opt.settings.get("plans", ["paper"] * len(trk.sections))
        for sec, f, o, plan in zip(trk.sections, fast.sections, opt.sections, plans):
            check_section(veh, sec, f, curves=method == "eco")
            # the reserve's running time, or the slowest run the searches reach where that is
            # sooner (a subsection too short or too slow to spend the whole reserve)
            slowest = slowest_time(veh, sec, settings=fastrail.SearchSettings(method=method), cap_s=(1 + reserve) * f.time_s)
            target = (1 + reserve) * f.time_s if slowest is None else min((1 + reserve) * f.time_s, slowest)
            check_section(veh, sec, o, target=target, curves=plan != "paper")
        check_section(veh, trk.sections[0], one, curves=method == "eco")
        for j in (fast, opt):
            assert finite(j.fuel_l) and math.isfinite(j.time_s) and math.isfinite(j.energy_kwh)
        path = tmp_path_factory.mktemp("fuzz") / "r.h5"
        opt.to_hdf5(path)
        back = fastrail.read_hdf5(path)
        assert back.time_s == opt.time_s and back.energy_kwh == pytest.approx(opt.energy_kwh, rel=1e-15)
    finally:
        signal.alarm(0)
