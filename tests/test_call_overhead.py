"""What keeps a library call near the kernel's speed (issue 15) without changing what it returns: the
memo on frozen inputs (fastrail.memo), packed records reused by identity, the reused record buffer
that is never cleared, and trajectories whose fields are made from the record on first use."""

import dataclasses
import pickle

import numpy as np
import pytest

import fastrail
from fastrail.kernels import layout as L
from fastrail.kernels.pack import pack_section, pack_vehicle
from fastrail.memo import by_identity
from fastrail.results import BATTERY_FIELDS, ELECTRIC_FIELDS, HYBRID_FIELDS, TRAJECTORY_FIELDS, Trajectory


class _Thing:
    pass


def test_by_identity_hits_the_same_objects_only():
    calls = []

    @by_identity(maxsize=3)
    def f(a, b):
        calls.append((a, b))
        return len(calls)

    a, b = _Thing(), _Thing()
    assert f(a, b) == 1 and f(a, b) == 1  # the same objects: memoised
    assert f(b, a) == 2  # another order is another key
    assert f(a, _Thing()) == 3
    assert f(b, a) == 2
    f(_Thing(), b)  # the fourth entry: the table was full and starts again
    assert f(a, b) == 5
    f.cache_clear()
    assert f(a, b) == 6


def test_by_identity_does_not_memoise_an_error_nor_confuse_equal_objects():
    tries = []

    @by_identity()
    def check(x):
        tries.append(x)
        if x[0] < 0:
            raise ValueError("negative")
        return x[0]

    bad = [-1]
    for _ in range(2):
        with pytest.raises(ValueError):
            check(bad)
    assert len(tries) == 2  # asked again, raised again
    one, other = [1], [1]
    assert check(one) == 1 and check(other) == 1
    assert len(tries) == 4  # equal lists, other objects: both computed


def test_packed_records_are_reused_by_identity_and_equal_by_value():
    track = fastrail.load_track("maintalbahn")
    sec = track.sections[3]
    assert pack_section(sec) is pack_section(sec)
    vehicle = fastrail.load_vehicle("vt642")
    assert pack_vehicle(vehicle) is pack_vehicle(vehicle)
    again = vehicle.replace()  # an equal vehicle, another object: the value cache shares the record
    assert again is not vehicle and pack_vehicle(again) is pack_vehicle(vehicle)
    rebuilt = fastrail.load_track("maintalbahn").sections[3]
    a, b = pack_section(sec), pack_section(rebuilt)
    assert a is not b and all(np.array_equal(x, y) for x, y in zip(a, b))


def _random_record(n, seed=0):
    rng = np.random.default_rng(seed)
    rec = rng.normal(size=(L.NREC, n + 7))
    for row in (L.REC_GEAR, L.REC_REGIME, L.REC_MODE):
        rec[row] = rng.integers(0, 7, size=n + 7)
    return rec


@pytest.mark.parametrize("hybrid, electric, battery", [(False, False, False), (True, False, False),
                                                       (False, True, False), (False, True, True)])
def test_lazy_trajectory_equals_the_record(hybrid, electric, battery):
    n = 40
    rec = _random_record(n)
    traj = Trajectory.from_record(rec, n, 39.5, 812.0, hybrid=hybrid, electric=electric, battery=battery)
    rec[:] = np.nan  # the caller's buffer is reused: the trajectory holds its own copy
    expected = _random_record(n)
    fields = dict(TRAJECTORY_FIELDS)
    fields.update(HYBRID_FIELDS if hybrid else {})
    fields.update(ELECTRIC_FIELDS if electric else {})
    fields.update(BATTERY_FIELDS if battery else {})
    for name in (*TRAJECTORY_FIELDS, *HYBRID_FIELDS, *ELECTRIC_FIELDS):
        value = getattr(traj, name)
        if name not in fields:
            assert value is None, name
            continue
        row = expected[fields[name][0], :n]
        if name in ("gear", "regime", "mode"):
            assert value.dtype == np.int64 and np.array_equal(value, row.astype(np.int64)), name
        else:
            assert value.dtype == np.float64 and np.array_equal(value, row), name
        assert getattr(traj, name) is value  # made once
    assert (traj.t_end_s, traj.s_end_m, len(traj)) == (39.5, 812.0, n)
    assert isinstance(traj, Trajectory) and repr(traj).startswith("Trajectory(t_s=array(")
    assert traj.is_hybrid == (hybrid or battery)
    assert sorted(traj.optional_fields()) == sorted(set(fields) - set(TRAJECTORY_FIELDS))


def test_lazy_trajectory_pickles_and_replaces_like_a_trajectory():
    n = 25
    rec = _random_record(n, seed=3)
    traj = Trajectory.from_record(rec, n, 24.2, 300.0, hybrid=True)
    _ = traj.v_m_s  # one field made, the others not yet
    for other in (pickle.loads(pickle.dumps(traj)), dataclasses.replace(traj), Trajectory(**{
            f.name: getattr(traj, f.name) for f in dataclasses.fields(Trajectory)})):
        for f in dataclasses.fields(Trajectory):
            a, b = getattr(traj, f.name), getattr(other, f.name)
            assert (a is None and b is None) or np.array_equal(a, b), f.name
    moved = dataclasses.replace(traj, t_end_s=30.0)
    assert moved.t_end_s == 30.0 and np.array_equal(moved.soc, traj.soc)


@pytest.mark.parametrize("name", ["vt642", "vt642-hybrid", "mireo-2", "mireo-plus-b"])
def test_repeated_library_calls_return_the_same(name):
    """The first call dispatches, the second types the records, the later ones call the compiled run
    directly into a buffer left as the previous run wrote it: every result the same, field by field."""
    vehicle, track = fastrail.load_vehicle(name), fastrail.load_track("maintalbahn")
    x = 0.1 if vehicle.hybrid_active else 0.0
    longer = fastrail.evaluate_section(vehicle, track, 12, 0.9, x=x, method="paper")  # leaves more columns in the buffer
    results = [fastrail.evaluate_section(vehicle, track, 3, 0.7, x=x, method="paper") for _ in range(4)]
    for r in results[1:]:
        for f in dataclasses.fields(r):
            a, b = getattr(results[0], f.name), getattr(r, f.name)
            if f.name == "trajectory":
                for g in dataclasses.fields(Trajectory):
                    ta, tb = getattr(a, g.name), getattr(b, g.name)
                    assert (ta is None and tb is None) or np.array_equal(ta, tb), g.name
            else:
                assert a == b or (a != a and b != b), f.name  # NaN where no battery
    assert len(results[0].trajectory) < len(longer.trajectory)
    assert results[0].trajectory.t_s[-1] + results[0].trajectory.dt_s[-1] == pytest.approx(results[0].time_s)


def test_chosen_settings_are_made_once_and_equal_a_replace():
    s = fastrail.SearchSettings(p_tol=2e-4)
    chosen = s.choose("curve", "paper")
    assert chosen is s.choose("curve", "paper")  # not validated again on every library call
    assert chosen == dataclasses.replace(s, braking="curve", method="paper")
    assert s.choose(None, "eco") == dataclasses.replace(s, method="eco", braking=None)
    with pytest.raises(fastrail.FastrailError, match="method must be one of"):
        s.choose(None, "fast")


def test_records_with_curves_are_kept_per_thread_and_runs_do_not_depend_on_what_ran_before():
    import threading

    from fastrail.kernels.pack_braking import packed_section
    from fastrail.kernels.section import run

    vehicle = fastrail.load_vehicle("vt642")
    sec = fastrail.load_track("maintalbahn").sections[5]  # a limit drop: coasting curves that move with p_va
    kept = packed_section(sec, vehicle, "eco")
    assert packed_section(sec, vehicle, "eco") is kept
    assert packed_section(sec, vehicle, "curve") is not kept
    other = []
    worker = threading.Thread(target=lambda: other.append(packed_section(sec, vehicle, "eco")))
    worker.start()
    worker.join()
    assert other[0] is not kept  # a run rebuilds its record's curves in place: never two threads on one
    veh, steps = pack_vehicle(vehicle), 2000
    for p_va in (1.6, 0.9, 1.3):  # the drop's coasting curve ends elsewhere at each
        run(veh, kept, sec.length_m, p_va, 0.8 * sec.length_m, 1.0, 0.0, 0.5, steps)
    for p_va in (1.3, 1.1, 0.8):
        fresh = packed_section(dataclasses.replace(sec), vehicle, "eco")  # another object: a new record
        args = (sec.length_m, p_va, 0.8 * sec.length_m, 1.0, 0.0, 0.5, steps)
        assert run(veh, kept, *args) == run(veh, fresh, *args)
