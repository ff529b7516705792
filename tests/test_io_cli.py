"""HDF5 round trip, damaged files, and the command line."""

import json
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

import fastrail
from fastrail.cli import main


def test_hdf5_round_trip(tmp_path, optimised_journey):
    path = tmp_path / "run.h5"
    optimised_journey.to_hdf5(path)
    back = fastrail.read_hdf5(path)
    assert back.fuel_l == pytest.approx(optimised_journey.fuel_l, rel=1e-15)
    assert back.time_s == pytest.approx(optimised_journey.time_s, rel=1e-15)
    assert back.distance_m == optimised_journey.distance_m
    assert back.settings == optimised_journey.settings
    assert json.loads(back.vehicle_json)["mass_kg"] == 88000.0
    assert json.loads(back.track_json)["name"] == "maintalbahn"
    for a, b in zip(back.sections, optimised_journey.sections):
        assert (a.index, a.p_va, a.s_cr_m, a.time_s, a.fuel_kg) == (b.index, b.p_va, b.s_cr_m, b.time_s, b.fuel_kg)
        np.testing.assert_array_equal(a.trajectory.v_m_s, b.trajectory.v_m_s)
        np.testing.assert_array_equal(a.trajectory.gear, b.trajectory.gear)
    with h5py.File(path) as f:
        ds = f["sections/0000/trajectory/v_m_s"]
        assert ds.attrs["units"] == "m/s"
        assert f["dwell_s"].attrs["units"] == "s"
    # no temporary file is left behind
    assert [p.name for p in tmp_path.iterdir()] == ["run.h5"]


def test_damaged_and_foreign_files(tmp_path):
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not an hdf5 file at all")
    with pytest.raises(fastrail.FastrailError, match="not a readable HDF5 file"):
        fastrail.read_hdf5(junk)
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(fastrail.FastrailError, match="not a fastrail journey file"):
        fastrail.read_hdf5(foreign)
    with pytest.raises(fastrail.FastrailError, match="no such file"):
        fastrail.read_hdf5(tmp_path / "nothing.h5")


def test_cli_optimise_writes_files(tmp_path, capsys):
    out, js = tmp_path / "r.h5", tmp_path / "s.json"
    assert main(["optimise", "--reserve", "0.1", "--jobs", "1", "--out", str(out), "--json", str(js)]) == 0
    text = capsys.readouterr().out
    assert "time-optimal" in text and "fuel-optimised" in text and "saving" in text
    summary = json.loads(js.read_text())
    assert summary["fuel-optimised"]["distance_m"] == pytest.approx(74338.0, abs=50)
    assert fastrail.read_hdf5(out).kind == "fuel-optimised"


def test_cli_errors_are_one_line(tmp_path, capsys):
    assert main(["optimise", "--vehicle", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown vehicle 'nope'" in err[0]
    bad = tmp_path / "bad.toml"
    bad.write_text("[[[")
    assert main(["optimise", "--track", str(bad)]) == 2
    assert "not valid TOML" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["optimise", "--reserve", "-1"])
    assert "outside the allowed range" in capsys.readouterr().err


def test_console_script_paper_runs():
    env = dict(os.environ)
    r = subprocess.run([sys.executable, "-m", "fastrail.cli", "paper", "--jobs", "1"], capture_output=True,
                       text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "Table I" in r.stdout and "(paper)" in r.stdout and "59.9" in r.stdout


def test_python_dash_m_fastrail_is_the_command():
    r = subprocess.run([sys.executable, "-m", "fastrail", "--help"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "paper" in r.stdout and "optimise" in r.stdout
