"""Regressions of issue 17's smaller slips: very short subsections, result paths, numbers that are not
numbers, n_jobs, the feasible range of a running time, a BOM in a TOML file, "an overlap"."""

import os

import pytest

import fastrail
from fastrail import FastrailError, InfeasibleError
from fastrail.cli import main
from fastrail.io.toml import load_track

from conftest import line

PAPER = fastrail.SearchSettings(method="paper")  # the tests of the sweep machinery run the paper's method


# --------------------------------------------------------------------------------------------
# stations a few metres apart


@pytest.mark.parametrize("length", [1.0, 2.0, 5.0, 10.0])
def test_very_short_subsections_optimise_like_time_optimal(vt642, simple, length):
    trk = line(length, limit_kmh=90.0)
    for vehicle in (vt642, simple):
        fast = fastrail.time_optimal(vehicle, trk, method="paper")
        opt = fastrail.optimise(vehicle, trk, n_jobs=1, method="paper")  # was: "running time 2.32 s cannot be met" at 1 m
        assert fast.time_s <= opt.time_s + 1e-6
        assert opt.time_s <= 1.10 * fast.time_s + 1e-3  # never more than the reserve asked for
        assert opt.energy_kwh <= fast.energy_kwh * (1 + 1e-6)


def test_short_subsection_in_a_line_and_in_a_sweep(tmp_path, simple):
    trk = fastrail.Track(stations_m=[0.0, 1.0, 3.0, 600.0], speed_limits=[(0.0, 600.0, 20.0)], dwell_s=5.0)
    opt = fastrail.optimise(simple, trk, n_jobs=1, method="paper")
    assert len(opt.sections) == 6
    res = fastrail.sweep(simple, trk, {"reserve": [0.05, 0.2]}, store=tmp_path / "s.h5", n_jobs=1, progress=False, settings=PAPER)
    assert (res.ran, res.failed) == (2, {})


def test_infeasible_running_times_name_the_feasible_range(vt642):
    trk = line(1000.0, limit_kmh=90.0)
    with pytest.raises(InfeasibleError, match=r"running_times_s\[0\] = 5000.00 s is above the maximum running time "
                                              r"\d+\.\d\d s \(feasible range \[\d+\.\d\d, \d+\.\d\d\] s\)"):
        fastrail.optimise(vt642, trk, n_jobs=1, running_times_s=[5000.0], method="paper")
    with pytest.raises(InfeasibleError, match=r"= 10.00 s is below the minimum running time .*feasible range \["):
        fastrail.optimise(vt642, trk, n_jobs=1, running_times_s=[10.0], method="paper")
    with pytest.raises(InfeasibleError, match=r"total_time_s = 5000.00 s cannot be met .*feasible range is \[\d"):
        fastrail.optimise(vt642, trk, n_jobs=1, total_time_s=5000.0, method="paper")


# --------------------------------------------------------------------------------------------
# result paths


def test_to_hdf5_and_json_onto_bad_paths_are_one_line(tmp_path, simple, capsys, monkeypatch):
    journey = fastrail.time_optimal(simple, line(800.0), method="paper")
    folder = tmp_path / "a-folder"
    folder.mkdir()
    with pytest.raises(FastrailError, match=r"cannot write .*a-folder: it is a directory"):
        journey.to_hdf5(folder)
    with pytest.raises(FastrailError, match=r"the folder .*nowhere does not exist"):
        journey.to_hdf5(tmp_path / "nowhere" / "j.h5")
    import h5py

    def full_disk(*args, **kw):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(h5py, "File", full_disk)
    with pytest.raises(FastrailError, match=r"cannot write .*j.h5: No space left on device$"):
        journey.to_hdf5(tmp_path / "j.h5")
    monkeypatch.undo()
    assert sorted(os.listdir(tmp_path)) == ["a-folder"]  # no hidden temporary file left
    trk = tmp_path / "short.toml"
    trk.write_text('kind = "track"\n[line]\nstations_m = [0.0, 800.0]\nreturn_journey = false\n'
                   '[speed_limits]\nforth_kmh = [[0.0, 800.0, 72.0]]\n')
    assert main(["optimise", "--track", str(trk), "--jobs", "1", "--json", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fastrail: error: cannot write ") and "a-folder" in err and "\n" not in err


# --------------------------------------------------------------------------------------------
# numbers are numbers


def test_strings_and_bools_are_not_numbers(tmp_path, vt642):
    with pytest.raises(FastrailError, match=r"speed_limits\[0\]\.value must be a number, got '25'"):
        fastrail.Track(stations_m=[0.0, 1000.0], speed_limits=[(0.0, 1000.0, "25")])
    with pytest.raises(FastrailError, match=r"stations_m\[1\] must be a number, got '1000'"):
        fastrail.Track(stations_m=[0.0, "1000"], speed_limits=[(0.0, 1000.0, 25.0)])
    with pytest.raises(FastrailError, match=r"dwell_s must be a number, got True"):
        fastrail.Track(stations_m=[0.0, 1000.0], speed_limits=[(0.0, 1000.0, 25.0)], dwell_s=True)
    with pytest.raises(FastrailError, match=r"reserve must be a number, got '0.1'"):
        fastrail.optimise(vt642, line(1000.0), reserve="0.1", method="paper")
    toml = tmp_path / "t.toml"
    toml.write_text('kind = "track"\n[line]\nstations_m = [0.0, 1000.0]\n'
                    '[speed_limits]\nforth_kmh = [[0.0, 1000.0, "100"]]\n')
    with pytest.raises(FastrailError, match=r"forth_kmh\[0\]\.v_kmh must be a number, got '100'"):
        load_track(toml)
    with pytest.raises(FastrailError, match=r"vehicle.mass_kg must be a number, got '80000'"):
        fastrail.sweep(vt642, line(1000.0), {"vehicle.mass_kg": ["80000"]}, store=tmp_path / "s.h5", settings=PAPER)
    import numpy as np

    assert fastrail.Track(stations_m=np.array([0.0, 1000.0]), speed_limits=[(0, 1000, np.float32(25))]).length_m == 1000


def test_n_jobs_as_it_behaves(tmp_path, simple):
    trk = line(800.0)
    with pytest.raises(FastrailError, match=r"n_jobs = 0 is outside the allowed range: -1 or \[1, 1024\]"):
        fastrail.optimise(simple, trk, n_jobs=0, method="paper")
    with pytest.raises(FastrailError, match=r"n_jobs must be -1 or a whole number in \[1, 1024\], got 2.0"):
        fastrail.optimise(simple, trk, n_jobs=2.0, method="paper")
    assert fastrail.optimise(simple, trk, n_jobs=-1, method="paper").time_s > 0  # -1: one worker per subsection
    res = fastrail.sweep(simple, trk, {"reserve": [0.1]}, store=tmp_path / "s.h5", n_jobs=-1, progress=False, settings=PAPER)
    assert res.ran == 1  # -1: one worker per CPU
    with pytest.raises(FastrailError, match=r"n_jobs = -2 is outside the allowed range: -1 or \[1, 4096\]"):
        fastrail.sweep(simple, trk, {"reserve": [0.1]}, store=tmp_path / "t.h5", n_jobs=-2, settings=PAPER)


# --------------------------------------------------------------------------------------------
# TOML and messages


def test_toml_with_a_byte_order_mark(tmp_path):
    toml = tmp_path / "bom.toml"
    toml.write_bytes("\ufeff".encode() + b'kind = "track"\n[line]\nstations_m = [0.0, 1000.0]\n'
                     b'[speed_limits]\nforth_kmh = [[0.0, 1000.0, 100.0]]\n')
    assert load_track(toml).length_m == 1000.0


def test_an_overlap():
    with pytest.raises(FastrailError, match=r"speed_limits has an overlap between 400 and 500 m"):
        fastrail.Track(stations_m=[0.0, 1000.0], speed_limits=[(0.0, 500.0, 20.0), (400.0, 1000.0, 25.0)])


def test_progress_bar_off_a_terminal(tmp_path, simple, capfd):
    trk = line(800.0)
    fastrail.sweep(simple, trk, {"reserve": [0.1, 0.2]}, store=tmp_path / "a.h5", n_jobs=1, settings=PAPER)  # stderr is no TTY
    assert capfd.readouterr().err == ""
    fastrail.sweep(simple, trk, {"reserve": [0.1, 0.2]}, store=tmp_path / "b.h5", n_jobs=1, progress=True, settings=PAPER)
    assert "2/2" in capfd.readouterr().err


def test_a_vehicle_that_cannot_start_even_on_level_track_is_told_so():
    """A starting force below the rolling resistance: the error names both forces, not an uphill of
    "0.0 permille" (the fuzz found a line whose steepest piece rounds to zero)."""
    trk = fastrail.Track(stations_m=[0.0, 1000.0], speed_limits=[(0.0, 1000.0, 20.0)],
                         gradients=[(0.0, 500.0, 1e-5)], dwell_s=0.0)
    veh = fastrail.load_vehicle("vt642").replace(adhesion_coefficient=0.001)
    with pytest.raises(fastrail.InfeasibleError, match="cannot start even on level track: its starting force of "
                                                       r"\d+ N is not above its rolling resistance of \d+ N"):
        fastrail.time_optimal(veh, trk, method="paper")
