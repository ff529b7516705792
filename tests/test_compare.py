"""fastrail.compare and ``fastrail compare``: the four powertrains on one line."""

import json

import pytest

import fastrail
from fastrail.cli import main

LINE = """kind = "track"
name = "short"
[line]
stations_m = [0.0, 2500.0, 5200.0]
dwell_s = 20.0
return_journey = false
[speed_limits]
forth_kmh = [[0.0, 5200.0, 100.0]]
"""


@pytest.fixture(scope="module")
def short_line(tmp_path_factory):
    path = tmp_path_factory.mktemp("line") / "short.toml"
    path.write_text(LINE)
    return path


def test_compare_same_running_times_and_co2(short_line):
    cmp = fastrail.compare(short_line, ["vt642", "mireo-2", "mireo-plus-b"], reserve=0.10, n_jobs=1,
                           co2_diesel_kg_l=3.0, co2_grid_kg_kwh=0.5, method="paper")
    diesel, emu, bemu = cmp.rows
    # one timetable: the diesel's time-optimal + 10 %, for all (dwell 20 s at the middle station)
    assert emu.time_s == pytest.approx(diesel.time_s, abs=0.01)
    assert bemu.time_s == pytest.approx(diesel.time_s, abs=0.01)
    assert diesel.co2_kg == pytest.approx(3.0 * diesel.fuel_l, rel=1e-12)
    assert emu.co2_kg == pytest.approx(0.5 * emu.energy_kwh, rel=1e-12)
    bev = fastrail.load_vehicle("mireo-plus-b")
    assert bemu.grid_kwh == pytest.approx(bemu.energy_kwh / bev.charging_efficiency, rel=1e-12)
    assert emu.fuel_l == 0.0 and diesel.grid_kwh == 0.0
    own = fastrail.compare(short_line, ["vt642", "mireo-2"], timing="own", n_jobs=1, method="paper")
    assert own.rows[1].time_s < diesel.time_s  # the EMU's own timetable is faster
    with pytest.raises(fastrail.FastrailError, match="timing"):
        fastrail.compare(short_line, ["vt642"], timing="mine", method="paper")


def test_compare_on_a_first_run_runs_the_vehicles_in_two_processes_with_the_same_rows(short_line, monkeypatch):
    import fastrail.kernels

    names = ["vt642", "vt642-hybrid", "mireo-2"]
    here = fastrail.compare(short_line, names, n_jobs=2, method="paper")
    # a cold cache as the decision sees it: the vehicles go to two loky workers (studies.first_run)
    monkeypatch.setattr(fastrail.kernels, "cache_is_cold", lambda: True)
    split = fastrail.compare(short_line, names, n_jobs=2, method="paper")
    assert repr(split.as_dicts()) == repr(here.as_dicts())  # bit for bit


def test_cli_compare_prints_every_vehicle(short_line, tmp_path, capsys):
    out_json = tmp_path / "cmp.json"
    rc = main(["compare", "--track", str(short_line), "--vehicles", "vt642,vt642-hybrid,mireo-2,mireo-plus-b",
               "--jobs", "1", "--co2-grid-kg-kwh", "0.4", "--json", str(out_json), "--method", "paper"])
    assert rc == 0
    out = capsys.readouterr().out
    for name in ("vt642 ", "vt642-hybrid", "mireo-2", "mireo-plus-b"):
        assert name in out
    assert "grid 0.4 kg/kWh" in out and "vt642's time-optimal + 10 %" in out
    data = json.loads(out_json.read_text())
    assert [r["vehicle"] for r in data["rows"]] == ["vt642", "vt642-hybrid", "mireo-2", "mireo-plus-b"]
    assert data["rows"][1]["fuel_l"] < data["rows"][0]["fuel_l"]  # the hybrid saves fuel
    assert data["rows"][2]["co2_kg"] == pytest.approx(0.4 * data["rows"][2]["grid_kwh"], rel=1e-12)


def test_cli_compare_bad_input(short_line, capsys):
    assert main(["compare", "--track", str(short_line), "--vehicles", "vt642,nosuch"]) == 2
    assert "unknown vehicle 'nosuch'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["compare", "--co2-diesel-kg-l", "-1"])
