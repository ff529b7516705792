"""Sweeps: same numbers as case-by-case optimisation, survive a kill, resume, Dask, bad specs."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import fastrail
from fastrail import FastrailError
from fastrail.cli import main
from fastrail.studies.sweep import read_sweep

PAPER = fastrail.SearchSettings(method="paper")  # the tests of the sweep machinery run the paper's method

LINE = fastrail.Track(stations_m=[0.0, 2500.0, 6000.0], speed_limits=[(0.0, 6000.0, 25.0)], dwell_s=20.0)
GRID = {"reserve": [0.05, 0.1, 0.2], "vehicle.mass_kg": [80000.0, 88000.0], "vehicle.aux_const_w": [12000.0, 20450.0]}


def journey(vehicle, mass, aux, reserve):
    import dataclasses

    v = vehicle.replace(mass_kg=mass, engine=dataclasses.replace(vehicle.engine, aux_const_w=aux))
    return fastrail.optimise(v, LINE, reserve=reserve, n_jobs=1, method="paper"), fastrail.time_optimal(v, LINE, method="paper")


def test_small_sweep_equals_case_by_case(tmp_path, vt642):
    res = fastrail.sweep(vt642, LINE, GRID, store=tmp_path / "s.h5", n_jobs=2, progress=False, settings=PAPER)
    assert (res.total, res.ran, res.skipped, res.failed) == (12, 12, 0, {})
    table = read_sweep(tmp_path / "s.h5")
    assert list(table["case_id"]) == list(range(12))
    for row in table:
        opt, fast = journey(vt642, row["vehicle.mass_kg"], row["vehicle.aux_const_w"], row["reserve"])
        assert row["fuel_l"] == pytest.approx(opt.fuel_l, rel=1e-12)
        assert row["time_s"] == pytest.approx(opt.time_s, rel=1e-12)
        assert row["fuel_time_optimal_l"] == pytest.approx(fast.fuel_l, rel=1e-12)
        assert row["saving_pct"] == pytest.approx(opt.saving_vs(fast), rel=1e-9)


def test_explicit_cases_and_resume_skips_done(tmp_path, vt642):
    cases = [{"reserve": 0.1, "track.dwell_s": 10.0}, {"reserve": 0.2, "track.dwell_s": 40.0}]
    store = tmp_path / "c.h5"
    first = fastrail.sweep(vt642, LINE, cases, store=store, n_jobs=1, progress=False, settings=PAPER)
    again = fastrail.sweep(vt642, LINE, cases, store=store, n_jobs=1, progress=False, settings=PAPER)
    assert (first.ran, again.ran, again.skipped) == (2, 0, 2)
    assert len(read_sweep(store)) == 2
    with pytest.raises(FastrailError, match="exists; pass resume=True"):
        fastrail.sweep(vt642, LINE, cases, store=store, n_jobs=1, resume=False, settings=PAPER)


# enough cases that the sweep is still running when the test kills it: warm, a case takes ~8 ms here,
# and 40 of them ended between two looks at the store (the store read 0 rows, then all 40)
N_KILLED = 160
_KILLED = textwrap.dedent(f"""
    import fastrail, sys
    line = fastrail.Track(stations_m=[0.0, 2500.0, 6000.0], speed_limits=[(0.0, 6000.0, 25.0)], dwell_s=20.0)
    grid = {{"reserve": [0.005 * k for k in range(1, {N_KILLED + 1})]}}
    fastrail.sweep("vt642", line, grid, store=sys.argv[1], n_jobs=1, batch_size=1, progress=False,
                   settings=fastrail.SearchSettings(method="paper"))
""")


def test_killed_sweep_loses_nothing_and_resumes(tmp_path, vt642):
    store = tmp_path / "k.h5"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED, str(store)])
    deadline = time.time() + 300
    rows = 0
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.01)
        if store.exists():
            try:
                rows = len(read_sweep(store))
            except FastrailError:
                rows = 0
            if rows >= 5:
                break
    assert proc.poll() is None, "the sweep ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    partial = read_sweep(store)  # the killed file stays readable
    assert 5 <= len(partial) < N_KILLED
    grid = {"reserve": [0.005 * k for k in range(1, N_KILLED + 1)]}
    res = fastrail.sweep("vt642", LINE, grid, store=store, n_jobs=2, progress=False, settings=PAPER)
    assert res.skipped == len(partial) and res.ran == N_KILLED - len(partial)
    table = read_sweep(store)
    assert list(table["case_id"]) == list(range(N_KILLED))  # every case exactly once
    clean = fastrail.sweep("vt642", LINE, grid, store=tmp_path / "clean.h5", n_jobs=2, progress=False, settings=PAPER)
    assert clean.ran == N_KILLED
    ref = read_sweep(tmp_path / "clean.h5")
    np.testing.assert_array_equal(table["fuel_l"], ref["fuel_l"])
    np.testing.assert_array_equal(table["time_s"], ref["time_s"])


def test_dask_local_cluster_matches_loky(tmp_path, vt642):
    pytest.importorskip("dask.distributed")
    grid = {"reserve": [0.05, 0.15], "vehicle.mass_kg": [80000.0, 88000.0]}
    loky = fastrail.sweep(vt642, LINE, grid, store=tmp_path / "l.h5", n_jobs=2, backend="loky", progress=False, settings=PAPER)
    dask = fastrail.sweep(vt642, LINE, grid, store=tmp_path / "d.h5", n_jobs=2, backend="dask", dask_local=2,
                          progress=False, settings=PAPER)
    assert loky.ran == dask.ran == 4
    a, b = read_sweep(tmp_path / "l.h5"), read_sweep(tmp_path / "d.h5")
    np.testing.assert_array_equal(a, b)


def test_threads_match_loky_and_a_serial_sweep(tmp_path, vt642):
    """The default backend (threads of this process, the kernels without the GIL) gives the rows of
    loky processes and of one worker, bit for bit, and refuses an unknown backend by name."""
    grid = {"reserve": [0.05, 0.15], "vehicle.mass_kg": [80000.0, 84000.0, 88000.0]}
    runs = {name: fastrail.sweep(vt642, LINE, grid, store=tmp_path / f"{name}.h5", progress=False, settings=PAPER,
                                      **kw)
            for name, kw in (("threads", dict(n_jobs=2)), ("loky", dict(n_jobs=2, backend="loky")),
                             ("serial", dict(n_jobs=1, backend="threads")))}
    assert all(r.ran == 6 and not r.failed for r in runs.values())
    ref = read_sweep(tmp_path / "serial.h5")
    for name in ("threads", "loky"):
        np.testing.assert_array_equal(read_sweep(tmp_path / f"{name}.h5"), ref)
    with pytest.raises(FastrailError, match=r"backend must be one of 'threads', 'loky', 'dask', got 'mpi'"):
        fastrail.sweep(vt642, LINE, grid, store=tmp_path / "x.h5", backend="mpi", settings=PAPER)


def test_bad_specs(tmp_path, vt642):
    with pytest.raises(FastrailError, match=r"unknown parameter path 'vehicle.wings'; valid paths: .*vehicle.mass_kg"):
        fastrail.sweep(vt642, LINE, {"vehicle.wings": [2]}, store=tmp_path / "a.h5", settings=PAPER)
    with pytest.raises(FastrailError, match="grid is empty"):
        fastrail.sweep(vt642, LINE, {}, store=tmp_path / "a.h5", settings=PAPER)
    with pytest.raises(FastrailError, match=r"grid\['reserve'\] is an empty list"):
        fastrail.sweep(vt642, LINE, {"reserve": []}, store=tmp_path / "a.h5", settings=PAPER)
    with pytest.raises(FastrailError, match=r"grid\['reserve'\] must be a list of values"):
        fastrail.sweep(vt642, LINE, {"reserve": 0.1}, store=tmp_path / "a.h5", settings=PAPER)
    with pytest.raises(FastrailError, match=r"case 1 .*reserve = -0.1 is outside the allowed range"):
        fastrail.sweep(vt642, LINE, {"reserve": [0.1, -0.1]}, store=tmp_path / "a.h5", settings=PAPER)
    with pytest.raises(FastrailError, match=r"case 0 .*vehicle.mass_kg must be a number, got 'heavy'"):
        fastrail.sweep(vt642, LINE, {"vehicle.mass_kg": ["heavy"]}, store=tmp_path / "a.h5", settings=PAPER)
    with pytest.raises(FastrailError, match="optimise_braking needs a hybrid"):
        fastrail.sweep(vt642, LINE, {"optimise_braking": [True]}, store=tmp_path / "a.h5", settings=PAPER)
    assert not (tmp_path / "a.h5").exists()  # nothing started
    store = tmp_path / "b.h5"
    fastrail.sweep(vt642, LINE, {"reserve": [0.1]}, store=store, progress=False, settings=PAPER)
    with pytest.raises(FastrailError, match="belongs to a different sweep"):
        fastrail.sweep(vt642, LINE, {"reserve": [0.2]}, store=store, progress=False, settings=PAPER)
    foreign = tmp_path / "f.h5"
    fastrail.optimise(vt642, LINE, n_jobs=1, method="paper").to_hdf5(foreign)
    with pytest.raises(FastrailError, match="not a fastrail sweep store"):
        read_sweep(foreign)


def test_hybrid_sweep_paths(tmp_path):
    hybrid = fastrail.load_vehicle("vt642-hybrid")
    grid = {"vehicle.battery.capacity_wh": [6000.0, 9000.0], "optimise_braking": [False]}
    res = fastrail.sweep(hybrid, LINE, grid, store=tmp_path / "h.h5", n_jobs=1, progress=False, settings=PAPER)
    assert res.ran == 2
    t = read_sweep(tmp_path / "h.h5")
    assert np.all(t["fuel_l"] < t["fuel_time_optimal_l"])


def test_cli_sweep_with_example_spec(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('vehicle = "vt642"\ntrack = "maintalbahn"\n[grid]\nreserve = [0.05, 0.1]\n')
    store = tmp_path / "cli.h5"
    assert main(["sweep", str(spec), "--store", str(store), "--jobs", "1", "--quiet", "--method", "paper"]) == 0
    assert "2 cases run" in capsys.readouterr().out
    assert main(["sweep", str(spec), "--store", str(store), "--quiet", "--method", "paper"]) == 2  # exists, no --resume
    assert "pass resume=True (--resume)" in capsys.readouterr().err
    assert main(["sweep", str(spec), "--store", str(store), "--resume", "--quiet", "--method", "paper"]) == 0
    assert "0 cases run, 2 already" in capsys.readouterr().out
    on_loky = tmp_path / "loky.h5"
    assert main(["sweep", str(spec), "--store", str(on_loky), "--backend", "loky", "--jobs", "2", "--quiet",
                 "--method", "paper"]) == 0
    np.testing.assert_array_equal(read_sweep(on_loky), read_sweep(store))
    with pytest.raises(SystemExit):
        main(["sweep", str(spec), "--store", str(tmp_path / "x.h5"), "--backend", "mpi"])
    assert "invalid choice: 'mpi'" in capsys.readouterr().err
    example = os.path.join(os.path.dirname(__file__), "..", "examples", "sweep_reserve_mass.toml")
    from fastrail.studies.sweep import expand_cases, load_spec

    assert len(expand_cases(load_spec(example)["grid"])) == 200


@pytest.mark.parametrize("name", ["mireo-2", "mireo-plus-b"])
def test_sweep_of_electric_vehicles_equals_case_by_case(tmp_path, name):
    """Electric kinds take the full journey path (supply, SOC through the stops): same numbers."""
    trk = fastrail.load_track("maintalbahn")
    res = fastrail.sweep(name, trk, {"reserve": [0.05, 0.10]}, store=tmp_path / "el.h5", n_jobs=1, progress=False, settings=PAPER)
    assert res.ran == 2 and not res.failed
    table = fastrail.read_sweep(tmp_path / "el.h5")
    for row in table:
        one = fastrail.optimise(name, trk, reserve=float(row["reserve"]), n_jobs=1, method="paper")
        assert row["energy_kwh"] == pytest.approx(one.energy_kwh, rel=1e-12)
        assert np.isnan(row["fuel_l"])


def test_a_sweep_with_other_settings_equals_case_by_case(tmp_path, vt642):
    """The sweep's time-optimal runs (its targets and baseline) follow the settings as ``optimise`` does: the
    eco family's and the braking curves' are the curves'. (They were the paper braking's: a sweep with
    ``settings=SearchSettings(method="eco")`` then failed its cases here, the search unable to meet targets
    below its own minimum times, and one with ``braking="curve"`` optimised other targets than ``optimise``.)"""
    line = fastrail.Track(stations_m=[0.0, 3000.0, 7000.0],
                          speed_limits=[(0.0, 4500.0, 100 / 3.6), (4500.0, 5500.0, 60 / 3.6), (5500.0, 7000.0, 100 / 3.6)],
                          gradients=[(1000.0, 2500.0, -0.02), (4000.0, 6000.0, 0.01)], dwell_s=20.0)
    for settings in (fastrail.SearchSettings(method="eco"), fastrail.SearchSettings(braking="curve", method="paper")):
        store = tmp_path / f"{settings.plan}.h5"
        res = fastrail.sweep(vt642, line, {"reserve": [0.1, 0.2]}, store=store, n_jobs=1, progress=False,
                             settings=settings)
        assert (res.ran, res.failed) == (2, {}), (settings, res.failed)
        table = read_sweep(store)
        assert len(table) == 2
        for row in table:
            opt = fastrail.optimise(vt642, line, reserve=row["reserve"], n_jobs=1, settings=settings)
            fast = fastrail.time_optimal(vt642, line, braking=settings.timing, method="paper")
            assert row["fuel_l"] == pytest.approx(opt.fuel_l, rel=1e-12), settings
            assert row["time_s"] == pytest.approx(opt.time_s, rel=1e-12), settings
            assert row["fuel_time_optimal_l"] == pytest.approx(fast.fuel_l, rel=1e-12), settings
