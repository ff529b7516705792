"""The sweep store under stress: two writers, a damaged store, a killed sweep (issue 17).

Every writer and every resume runs in a subprocess with a timeout, so a hang fails the test instead
of stalling it. Profiles: ``FASTRAIL_FUZZ=ci`` (default: a few repetitions each) and
``FASTRAIL_FUZZ=long`` (20 each, as the issue asks).
"""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

import fastrail
from fastrail import FastrailError
from fastrail.io.sweep_store import _salvage, read_sweep

PAPER = fastrail.SearchSettings(method="paper")  # the tests of the sweep machinery run the paper's method

LONG = os.environ.get("FASTRAIL_FUZZ") == "long"
SRC = os.path.join(os.path.dirname(__file__), "..", "src")

# a tiny sweep: the simple vehicle of conftest on a 1.5 km line, a few milliseconds per case
_WRITER = textwrap.dedent("""
    import json, os, sys, time
    import fastrail

    def sweep(store, backend, n):
        vehicle = fastrail.SimpleVehicle(mass_kg=80000.0, rot_factor=1.06, force_max_n=90000.0, power_max_w=600e3,
                                         brake_decel_m_s2=0.8, davis_a_n=1500.0, davis_b_n_s_m=30.0,
                                         davis_c_n_s2_m2=5.0, efficiency=0.85, regen_fraction=0.0, speed_max_m_s=40.0)
        line = fastrail.Track(stations_m=[0.0, 800.0, 1500.0], speed_limits=[(0.0, 1500.0, 20.0)], dwell_s=10.0)
        grid = {"vehicle.mass_kg": [60000.0 + 10.0 * k for k in range(n)]}
        kw = dict(backend="dask", dask_local=1) if backend == "dask" else dict(
            backend=backend if backend in ("threads", "loky") else "threads", n_jobs=1 if backend == "serial" else 2)
        t0 = time.time()
        try:
            r = fastrail.sweep(vehicle, line, grid, store=store, progress=False, batch_size=4,
                               settings=fastrail.SearchSettings(method="paper"), **kw)
            out = {"ran": r.ran, "skipped": r.skipped}
        except fastrail.FastrailError as exc:
            out = {"refused": str(exc)}
        out.update(pid=os.getpid(), seconds=time.time() - t0, end=time.time())
        return out

    if __name__ == "__main__":  # Dask's worker processes import this file again
        backend, n = sys.argv[1], int(sys.argv[2])
        for store in sys.argv[3:]:
            print(json.dumps({"store": store, **sweep(store, backend, n)}), flush=True)
""")


@pytest.fixture(scope="module")
def writer(tmp_path_factory):
    path = tmp_path_factory.mktemp("writer") / "writer.py"
    path.write_text(_WRITER)
    return str(path)


def _env():
    return {**os.environ, "PYTHONPATH": os.path.abspath(SRC) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def _start(writer, backend, n, *stores):
    return subprocess.Popen([sys.executable, writer, backend, str(n), *map(str, stores)], stdout=subprocess.PIPE,
                            text=True, env=_env())


def _outputs(proc, timeout):
    out, _ = proc.communicate(timeout=timeout)
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def _rows(store):
    with h5py.File(store, "r") as f:
        rows = f["rows"][()]
    return rows[np.argsort(rows["case_id"], kind="stable")]


@pytest.fixture(scope="module")
def reference(writer, tmp_path_factory):
    """A finished 24-case store (and its rows) that the damage tests copy."""
    store = tmp_path_factory.mktemp("reference") / "ref.h5"
    (out,) = _outputs(_start(writer, "serial", 24, store), 120)
    assert out["ran"] == 24
    return store, _rows(store)


# --------------------------------------------------------------------------------------------
# two writers


TWO_WRITERS = ([("loky", 0.1 + 4.9 * k / 19) for k in range(0, 20, 2)] + [("dask", 0.1 + 4.9 * k / 19)
                                                                         for k in range(1, 20, 2)]
               if LONG else [("loky", 0.1), ("loky", 1.5), ("threads", 0.5), ("dask", 0.5)])


@pytest.mark.parametrize("backend,delay", TWO_WRITERS)
def test_second_writer_is_refused(tmp_path, writer, backend, delay):
    if backend == "dask":
        pytest.importorskip("dask.distributed")
    store = tmp_path / "s.h5"
    n = int(500 * (delay + 3.0))  # the first writer outlives the second one's start and refusal
    first = _start(writer, backend, n, store)
    time.sleep(delay)
    second = _start(writer, backend, n, store)
    (a,), (b,) = _outputs(first, 300), _outputs(second, 300)
    refused = [o for o in (a, b) if "refused" in o]
    assert len(refused) == 1, (a, b)
    (loser,) = refused
    winner = b if loser is a else a
    assert f"is being written by another sweep (pid {winner['pid']} on " in loser["refused"]
    assert winner["end"] > loser["end"], "the first writer finished before the second was refused"
    assert (winner["ran"], winner["skipped"]) == (n, 0)
    table = read_sweep(store)
    assert list(table["case_id"]) == list(range(n))  # every case exactly once
    assert sorted(os.listdir(tmp_path)) == ["s.h5"]  # no lock file, no temporary file


def test_lock_names_live_writer_and_stale_lock_is_taken_over(tmp_path, simple):
    from fastrail.io.sweep_store import _live_writer, _WriterLock

    store = str(tmp_path / "s.h5")
    lock = _WriterLock(store).acquire()
    try:
        assert f"pid {os.getpid()} on " in _live_writer(store)
        with pytest.raises(FastrailError, match=rf"is being written by another sweep \(pid {os.getpid()} on "):
            _WriterLock(store).acquire()
        line = fastrail.Track(stations_m=[0.0, 800.0], speed_limits=[(0.0, 800.0, 20.0)], return_journey=False)
        with pytest.raises(FastrailError, match="is being written by another sweep"):
            fastrail.sweep(simple, line, {"reserve": [0.1]}, store=store, progress=False, settings=PAPER)
    finally:
        lock.release()
    assert _live_writer(store) is None and not os.path.exists(store + ".lock")
    # a lock file nobody holds (its writer was killed) is stale: taken over at once
    with open(store + ".lock", "w") as fh:
        json.dump({"pid": 999999, "host": "elsewhere", "started": "then"}, fh)
    assert _live_writer(store) is None
    _WriterLock(store).acquire().release()


# --------------------------------------------------------------------------------------------
# a damaged store


N_DAMAGED = 20 if LONG else 4


def test_damaged_store_resumes_within_seconds(tmp_path, writer, reference):
    ref_store, ref_rows = reference
    size = os.path.getsize(ref_store)
    with h5py.File(ref_store, "r") as f:
        first_row = f["rows"].id.get_chunk_info(0).byte_offset  # before it: the header, no row to recover
    rng = random.Random(17)
    cases = []
    for k in range(2 * N_DAMAGED):
        folder = tmp_path / f"d{k}"
        folder.mkdir()
        store = folder / "s.h5"
        shutil.copy(ref_store, store)
        cut = rng.randrange(0, size)
        os.truncate(store, cut)
        if k % 2:  # and a garbage tail
            with open(store, "ab") as fh:
                fh.write(rng.randbytes(rng.randrange(1, 4096)))
        (folder / "s.h5.recover.tmp").write_bytes(b"left by a recovery killed outright")
        cases.append((store, cut, store.read_bytes()))
    outs = _outputs(_start(writer, "serial", 24, *[c[0] for c in cases]), 30 * len(cases) + 30)
    assert len(outs) == len(cases)
    for (store, cut, damaged), out in zip(cases, outs):
        assert out["seconds"] < 30, out
        if "refused" in out:
            # only a store cut inside its header: nothing says which sweep it is; left untouched
            assert cut < first_row, out
            assert "is not a readable fastrail sweep store" in out["refused"]
            assert store.read_bytes() == damaged
            continue
        assert out["ran"] + out["skipped"] == 24
        rows = _rows(store)
        assert list(rows["case_id"]) == list(range(24))
        assert rows.tobytes() == ref_rows.tobytes()  # the recovered rows and the rerun ones, bit for bit
        assert sorted(os.listdir(store.parent)) == ["s.h5"]


def test_damaged_store_reads_and_truncation_recovers_rows(tmp_path, reference):
    ref_store, ref_rows = reference
    store = tmp_path / "half.h5"
    shutil.copy(ref_store, store)
    size = os.path.getsize(store)
    os.truncate(store, int(0.8 * size))
    t0 = time.perf_counter()
    table = read_sweep(store)  # no hang: every complete row, in a fraction of a second
    assert time.perf_counter() - t0 < 10
    assert 0 < len(table) < 24
    want = ref_rows[table["case_id"]]
    np.testing.assert_array_equal(table["energy_kwh"], want["energy_kwh"])
    np.testing.assert_array_equal(table["vehicle.mass_kg"], want["parameters"][:, 0])
    garbage = tmp_path / "garbage.h5"
    garbage.write_bytes(b"not an HDF5 file at all" * 100)
    with pytest.raises(FastrailError, match="is not a readable fastrail sweep store"):
        read_sweep(garbage)


# --------------------------------------------------------------------------------------------
# a killed sweep


N_KILLS = 20 if LONG else 3


def test_killed_at_random_moments_loses_nothing(tmp_path, writer):
    n = 300
    (ref,) = _outputs(_start(writer, "serial", n, tmp_path / "ref.h5"), 120)
    assert ref["ran"] == n
    ref_rows = _rows(tmp_path / "ref.h5")
    rng = random.Random(1717)
    for trial in range(N_KILLS):
        folder = tmp_path / f"k{trial}"
        folder.mkdir()
        store = folder / "s.h5"
        proc = _start(writer, "serial", n, store)
        at = rng.uniform(0.3, 2.5)
        t0 = time.time()
        while time.time() - t0 < at:  # readers keep working while the sweep writes
            if store.exists():
                try:
                    seen = read_sweep(store)
                except FastrailError:
                    seen = None  # created but not yet in place
                if seen is not None:
                    np.testing.assert_array_equal(seen["energy_kwh"], ref_rows["energy_kwh"][seen["case_id"]])
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.communicate()
        before = _salvage(str(store))[1] if store.exists() else ref_rows[:0]  # what the killed sweep committed
        (out,) = _outputs(_start(writer, "serial", n, store), 120)
        assert out["skipped"] == before.size and out["ran"] == n - before.size, (at, out)
        rows = _rows(store)
        assert list(rows["case_id"]) == list(range(n))  # none lost, none twice
        assert rows.tobytes() == ref_rows.tobytes()
        assert rows[before["case_id"]].tobytes() == before.tobytes()
        assert sorted(os.listdir(folder)) == ["s.h5"]


# --------------------------------------------------------------------------------------------
# paths


def test_store_path_errors_are_one_line(tmp_path, simple, monkeypatch):
    line = fastrail.Track(stations_m=[0.0, 800.0], speed_limits=[(0.0, 800.0, 20.0)], return_journey=False)
    (tmp_path / "dir.h5").mkdir()
    with pytest.raises(FastrailError, match=r"cannot write .*dir.h5: it is a directory"):
        fastrail.sweep(simple, line, {"reserve": [0.1]}, store=tmp_path / "dir.h5", progress=False, settings=PAPER)
    with pytest.raises(FastrailError, match=r"cannot read .*dir.h5: it is a directory"):
        read_sweep(tmp_path / "dir.h5")
    with pytest.raises(FastrailError, match=r"the folder .*missing does not exist"):
        fastrail.sweep(simple, line, {"reserve": [0.1]}, store=tmp_path / "missing" / "s.h5", progress=False, settings=PAPER)
    import h5py as h5

    real = h5.File

    def full_disk(name, mode="r", *args, **kw):
        if mode == "w":
            raise OSError(28, "No space left on device")
        return real(name, mode, *args, **kw)

    monkeypatch.setattr(h5, "File", full_disk)
    with pytest.raises(FastrailError, match=r"cannot write .*full.h5: No space left on device"):
        fastrail.sweep(simple, line, {"reserve": [0.1]}, store=tmp_path / "full.h5", progress=False, settings=PAPER)
    monkeypatch.undo()
    assert sorted(os.listdir(tmp_path)) == ["dir.h5"]


def test_store_of_format_version_1_reads_and_resumes(tmp_path, simple):
    """A store written before one row per chunk (one dataset per column) reads, and a resume rebuilds it."""
    line = fastrail.Track(stations_m=[0.0, 800.0, 1500.0], speed_limits=[(0.0, 1500.0, 20.0)], dwell_s=10.0)
    grid = {"reserve": [0.05, 0.1, 0.2]}
    new = tmp_path / "new.h5"
    fastrail.sweep(simple, line, grid, store=new, n_jobs=1, progress=False, settings=PAPER)
    rows = _rows(new)
    old = tmp_path / "old.h5"
    with h5py.File(new, "r") as src, h5py.File(old, "w", libver="latest") as dst:
        for k in ("format", "spec", "spec_hash", "paths"):
            dst.attrs[k] = src.attrs[k].decode()  # variable-length strings, as version 1 wrote them
        dst.attrs["n_cases"] = src.attrs["n_cases"]
        for name in rows.dtype.names:
            dst.create_dataset(name, data=rows[name], maxshape=(None,) + rows[name].shape[1:], chunks=True)
    assert read_sweep(old).tobytes() == read_sweep(new).tobytes()
    res = fastrail.sweep(simple, line, grid, store=old, n_jobs=1, progress=False, settings=PAPER)
    assert (res.ran, res.skipped) == (0, 3)
    assert _rows(old).tobytes() == rows.tobytes()
