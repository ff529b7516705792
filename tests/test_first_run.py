"""The first run (issue 15): it says that it compiles, and only then; ``fastrail paper``'s and ``fastrail
compare``'s runs compile in two processes at once, with the same results, and a lock keeps their
shared JIT cache sound."""

import subprocess
import sys
import textwrap
import time

import pytest

from fastrail.cli import main
from fastrail.kernels import _jit
from fastrail.studies import paper_runs as pr
from fastrail.studies.first_run import FirstRun, in_two_processes


def test_cache_is_cold_until_a_kernel_is_on_disk(tmp_path, monkeypatch):
    monkeypatch.setattr(_jit, "CACHE_DIR", str(tmp_path / "none"))
    assert _jit.cache_is_cold()
    monkeypatch.setattr(_jit, "CACHE_DIR", str(tmp_path))
    assert _jit.cache_is_cold()
    (tmp_path / "section.run-1.py311.nbi").write_bytes(b"")
    assert not _jit.cache_is_cold()


def test_cli_says_it_compiles_on_a_cold_cache(monkeypatch, capsys):
    import fastrail.kernels as kernels

    for cold in (True, False):
        monkeypatch.setattr(kernels, "cache_is_cold", lambda cold=cold: cold)
        assert main(["optimise", "--track", "no-such-line", "--jobs", "1"]) == 2  # stops at the track, fast
        err = capsys.readouterr().err
        assert ("compiling kernels, first run only" in err) is cold


def _figures(runs):
    """Every number the paper command prints or writes, from one PaperRuns."""
    out = []
    for j in (runs.fastest, runs.optimised, runs.hybrid_fastest, runs.hybrid_1, runs.hybrid_2):
        out.append((j.time_s, j.fuel_l, j.braking_energy_wheel_kwh, j.recuperated_kwh))
        out.extend((s.time_s, s.fuel_kg, s.soc_end) for s in j.sections)
    for label, j, base, note in runs.beyond:
        out.append((label, j.time_s, j.fuel_l, base.fuel_l, note))
    return out


def test_the_two_process_split_gives_the_runs_of_one_process():
    one = pr.paper_runs(2, reference=False, split=False)
    two = pr.paper_runs(2, reference=False, split=True)
    assert repr(_figures(two)) == repr(_figures(one))  # bit for bit (repr: a diesel's SOC is nan)
    assert two.gaps is None and len(two.beyond) == 7
    # every run behind Tables I and II and the rows beyond them is the paper's method, but the eco row
    for j in (one.fastest, one.hybrid_fastest):
        assert j.settings.get("braking", "paper") == "paper"
    for j in [one.optimised, one.hybrid_1, one.hybrid_2] + [j for label, j, _, _ in one.beyond if "eco" not in label]:
        assert j.settings["method"] == "paper", j.kind
    assert [j.settings["method"] for label, j, _, _ in one.beyond if "eco regime" in label] == ["eco"]


def test_the_split_is_for_a_cold_cache_with_two_workers(monkeypatch):
    import fastrail.kernels

    monkeypatch.setattr(fastrail.kernels, "cache_is_cold", lambda: True)
    assert in_two_processes(2) and not in_two_processes(1)
    monkeypatch.setattr(fastrail.kernels, "cache_is_cold", lambda: False)
    assert not in_two_processes(2)


@pytest.mark.skipif(sys.platform == "win32", reason="the lock uses fcntl")
def test_a_kernel_is_written_to_the_cache_only_under_the_lock(tmp_path):
    """A process that compiles a cached kernel waits while another holds the cache's save lock, then
    writes it: two processes never write one function's index at once (``kernels._jit``)."""
    (tmp_path / "kern.py").write_text(textwrap.dedent("""
        from fastrail.kernels._jit import jit

        @jit
        def plus_one(x):
            return x + 1
    """))
    env = {**__import__("os").environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(tmp_path)}
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent("""
        import fcntl, os, sys
        from fastrail.kernels._jit import CACHE_SAVE_LOCK
        os.makedirs(os.path.dirname(CACHE_SAVE_LOCK), exist_ok=True)
        with open(CACHE_SAVE_LOCK, "a") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            print("held", flush=True)
            sys.stdin.read()
    """)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert holder.stdout.readline().strip() == "held"
        # the writer says when Numba has compiled the kernel, which is before it saves it
        writer = subprocess.Popen([sys.executable, "-c", textwrap.dedent("""
            from numba.core import event

            class Compiled(event.Listener):
                def on_start(self, ev):
                    pass

                def on_end(self, ev):
                    print("compiled", flush=True)

            event.register("numba:compile", Compiled())
            import kern
            print(kern.plus_one(1), flush=True)
        """)], stdout=subprocess.PIPE, text=True, env=env)
        assert writer.stdout.readline().strip() == "compiled"
        time.sleep(1.0)
        assert writer.poll() is None
        assert not list((tmp_path / "cache").rglob("*.nbi"))
    finally:
        holder.communicate(timeout=30)  # closes its stdin: the holder lets go of the lock
    out, _ = writer.communicate(timeout=60)
    assert writer.returncode == 0 and out.strip() == "2"
    assert len(list((tmp_path / "cache").rglob("*plus_one*.nbi"))) == 1


def test_an_error_in_a_worker_is_the_error_of_the_call():
    from fastrail.errors import FastrailError
    from fastrail.io.toml import load_vehicle

    first = FirstRun(2, split=True)
    assert [v.name for v in first.map(load_vehicle, [("vt642",), ("mireo-2",)])] == ["vt642", "mireo-2"]
    with pytest.raises(FastrailError, match="unknown vehicle 'nope'"):
        first.map(load_vehicle, [("vt642",), ("nope",)])
    # and the next call starts new workers
    assert first.map(load_vehicle, [("vt642-hybrid",)])[0].name == "vt642-hybrid"


def test_a_command_that_fails_stops_the_compiles_it_started():
    import fastrail

    vehicle, track = fastrail.load_vehicle("vt642-hybrid"), fastrail.load_track("maintalbahn")
    with pytest.raises(fastrail.FastrailError, match="stop here"):
        with FirstRun(2, split=True) as first:
            first.compile_step_loops([vehicle], track, here=[vehicle.timing_vehicle()])
            assert first.compiling == 1  # the hybrid's step loop (its diesel timing runs here)
            raise fastrail.FastrailError("stop here")
    assert first.compiling == 0
    with FirstRun(2, split=True) as first:  # and a new pool works
        first.compile_step_loops([vehicle], track)
    assert first.compiling == 0
