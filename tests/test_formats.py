"""Other tools' formats: TractiveEffortVehicle, resistance laws, the railtoolkit / OSRD / TTOBench
readers (round trips, bad files, a fuzz), and the CSV / data-frame writers."""

import copy
import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fastrail
from fastrail import io as fio
from fastrail.errors import FastrailError
from fastrail.io import osrd, railtoolkit, tabular, ttobench
from fastrail.vehicles.resistance import Composite, Davis, Sauthoff, Strahl, Wende, force_n

from conftest import line, simple_vehicle

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "formats"
TRAIN = EXAMPLES / "railtoolkit_train.yaml"
PATH = EXAMPLES / "railtoolkit_path.yaml"
OSRD = EXAMPLES / "osrd_rolling_stock.json"
TTO = EXAMPLES / "ttobench_line.json"
G = 9.80665


def example(path):
    text = path.read_text()
    return json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)


def dump(doc, path):
    if path.suffix == ".json":
        path.write_text(json.dumps(doc))
    else:
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def track_fields(t):
    return (t.stations_m, t.speed_limits, t.gradients, t.speed_limits_back, t.dwell_s, t.names, t.return_journey,
            t.name, t.v_start_m_s, t.v_end_m_s)


# ---------------------------------------------------------------- resistance laws and the vehicle


def test_resistance_laws_match_trainruns_docstring_values():
    # TrainRuns.jl src/formulary.jl: the doc examples of its three resistance functions at 15 m/s
    # for its test trains (freight.yaml: DB V90 and 10 Facs 124; longdistance.yaml: 5 coaches)
    assert force_n(Wende(2.2, 0.0, 10.0), 80000.0, 15.0) == pytest.approx(5461.127252, rel=1e-12)
    assert force_n(Strahl(1.4, 3.9), 10 * 84000.0, 15.0) == pytest.approx(20900.732702639998, rel=1e-12)
    assert force_n(Sauthoff(2.0, 0.715, 3.64), 4 * 70000.0 + 78000.0, 15.0) == pytest.approx(14461.2708244928,
                                                                                          rel=1e-12)


def test_davis_coefficients_are_the_laws_expanded():
    v = np.linspace(0.0, 60.0, 13)
    v00, dv = 100 / 3.6, 15 / 3.6
    m = 123456.0
    wende = Wende(3.0, 1.4, 2.5, traction_mass_share=0.6)
    direct = G * m / 1000 * (0.6 * 3.0 + 0.4 * 1.4 + 2.5 * ((v + dv) / v00) ** 2)
    np.testing.assert_allclose(force_n(wende, m, v), direct, rtol=1e-12)
    sauthoff = Sauthoff(1.0, 0.3, 0.9, delta_v_air_m_s=3.0)
    np.testing.assert_allclose(force_n(sauthoff, m, v),
                               G * m / 1000 * (1.0 + 0.3 * v / v00 + 0.9 * ((v + 3.0) / v00) ** 2), rtol=1e-12)
    np.testing.assert_allclose(force_n(Strahl(1.4, 3.9), m, v), G * m / 1000 * (1.4 + 3.9 * (v / v00) ** 2),
                               rtol=1e-12)
    assert Davis(1000.0, 20.0, 5.0).davis(1.0) == Davis(1000.0, 20.0, 5.0).davis(9e5) == (1000.0, 20.0, 5.0)
    both = Composite(((wende, 80000.0), (Davis(100.0, 1.0, 0.5), 1.0)))
    np.testing.assert_allclose(force_n(both, None, v), force_n(wende, 80000.0, v) + 100 + v + 0.5 * v ** 2)


def te_vehicle(**changes):
    kw = dict(mass_kg=100000.0, rot_factor=1.08, effort_curve=[(0.0, 150000.0), (10.0, 150000.0), (40.0, 40000.0)],
              brake_decel_m_s2=0.6, resistance=Davis(2000.0, 30.0, 6.0), efficiency=0.85, speed_max_m_s=40.0)
    kw.update(changes)
    return fastrail.TractiveEffortVehicle(**kw)


def test_tractive_effort_vehicle_data_for_the_kernel():
    v = te_vehicle()
    np.testing.assert_array_equal(v.effort_speeds_m_s, [0.0, 10.0, 40.0])
    np.testing.assert_array_equal(v.effort_forces_n, [150000.0, 150000.0, 40000.0])
    assert (v.davis_a_n, v.davis_b_n_s_m, v.davis_c_n_s2_m2) == (2000.0, 30.0, 6.0)
    # piecewise linear, constant beyond the ends
    assert v.force_max_n(25.0) == pytest.approx(95000.0)
    np.testing.assert_allclose(v.force_max_n(np.array([-1.0, 0.0, 5.0, 40.0, 90.0])),
                               [150000.0, 150000.0, 150000.0, 40000.0, 40000.0])
    assert v.resistance_n(10.0) == pytest.approx(2000.0 + 300.0 + 600.0)
    assert v.replace(mass_kg=90000.0).mass_kg == 90000.0
    assert fastrail.load_vehicle(v) is v
    assert v.kind == "tractive-effort" and v.accel_max_m_s2 == math.inf


@pytest.mark.parametrize("changes, words", [
    (dict(mass_kg=-5.0), ["mass_kg", "allowed range"]),
    (dict(mass_kg=0.0), ["mass_kg", "allowed range"]),
    (dict(effort_curve=[]), ["effort_curve", "at least one"]),
    (dict(effort_curve=[(0.0, 1e5), (20.0, 5e4), (10.0, 4e4)]), ["effort_curve", "strictly increasing"]),
    (dict(effort_curve=[(0.0, 1e5), (20.0, -1.0)]), ["effort_curve[1].force_n", "allowed range"]),
    (dict(effort_curve=[(0.0, 0.0), (20.0, 0.0)]), ["effort_curve", "positive"]),
    (dict(effort_curve="fast"), ["effort_curve"]),
    (dict(rot_factor=0.9), ["rot_factor", "[1, 2]"]),
    (dict(brake_decel_m_s2=-0.5), ["brake_decel_m_s2"]),
    (dict(resistance=(1.0, 2.0, 3.0)), ["resistance", "Davis"]),
    (dict(resistance=Davis(1e6, 0.0, 0.0)), ["Davis A", "allowed range"]),
    (dict(efficiency=0.0), ["efficiency"]),
    (dict(accel_max_m_s2=0.0), ["accel_max_m_s2"]),
])
def test_tractive_effort_vehicle_validation(changes, words):
    with pytest.raises(FastrailError) as err:
        te_vehicle(**changes)
    msg = str(err.value)
    assert "\n" not in msg and all(w in msg for w in words), msg


def test_resistance_law_validation():
    with pytest.raises(FastrailError, match="f0_permille"):
        Strahl(-1.0, 2.0)
    with pytest.raises(FastrailError, match="traction_mass_share"):
        Wende(2.0, 1.0, 1.0, traction_mass_share=1.5)
    with pytest.raises(FastrailError, match="at least one"):
        Composite(())
    with pytest.raises(FastrailError, match=r"parts\[0\]"):
        Composite(((Davis(1, 1, 1), -3.0),))


def test_tractive_effort_vehicle_runs():
    # the kernel runs it on the simple family (tests/test_tractive_effort.py holds kernel == twin)
    assert fastrail.time_optimal(te_vehicle(), line(2000.0), method="paper").time_s > 0.0


@pytest.mark.parametrize("law", [Davis(1.0, 2.0, 3.0), Strahl(1.5, 2.5), Sauthoff(1.0, 1.5, 2.0),
                                 Wende(2.0, 1.0, 3.0, traction_mass_share=0.6),
                                 Composite(((Wende(2.0, 1.0, 3.0), 60e3), (Strahl(1.5, 2.5, 1.0), 400e3)))])
def test_resistance_laws_round_trip_through_their_fields(law):
    # a result's vehicle JSON holds the law as its fields (dataclasses.asdict); it is rebuilt from them
    import dataclasses
    import json

    from fastrail.vehicles.resistance import law_from_dict

    assert law_from_dict(json.loads(json.dumps(dataclasses.asdict(law)))) == law
    with pytest.raises(FastrailError, match="no law has the fields"):
        law_from_dict({"a_n": 1.0})


# ---------------------------------------------------------------- round trips of the readers


def test_railtoolkit_train_round_trip():
    loco_m, coach_m, coach_full = 84000.0, 45000.0, 51000.0
    wende = Wende(2.5, 0.0, 1.2, traction_mass_share=84000.0 / 84000.0)
    expected = fastrail.TractiveEffortVehicle(
        mass_kg=loco_m + 3 * coach_full, rot_factor=(1.09 * loco_m + 3 * 1.04 * coach_m) / (loco_m + 3 * coach_m),
        effort_curve=[(v / 3.6, f) for v, f in ((0.0, 250000), (40.0, 250000), (80.0, 140000), (120.0, 93000),
                                                (160.0, 70000))],
        brake_decel_m_s2=0.45, resistance=Composite(((wende, loco_m), (Sauthoff(1.0, 0.2, 0.8), 3 * coach_full))),
        speed_max_m_s=160 / 3.6, name="Example regional train")
    assert fio.read_railtoolkit_train(TRAIN) == expected
    assert fastrail.load_vehicle(str(TRAIN)) == expected
    assert fio.read_vehicle_file(TRAIN) == expected


def test_railtoolkit_multiple_unit_and_freight(tmp_path):
    # TrainRuns.jl's own test trains, cut short: a multiple unit (local.yaml) and a freight train
    mu = {"schema": railtoolkit.ROLLING_STOCK_SCHEMA, "schema_version": "2022.05",
          "trains": [{"name": "Regional Train", "id": "RB50-1", "formation": ["DB_BR_642"]}],
          "vehicles": [{"name": "Siemens Desiro Classic", "id": "DB_BR_642", "vehicle_type": "multiple unit",
                        "power_type": "diesel", "length": 41.7, "mass": 68.0, "load_limit": 20.0,
                        "mass_traction": 45.333, "speed_limit": 120, "a_braking": -0.4253, "rotation_mass": 1.08,
                        "base_resistance": 3.0, "rolling_resistance": 1.4, "air_resistance": 0.0039,
                        "tractive_effort": [[0.0, 94400], [1.0, 94400], [2.0, 92800]]}]}
    v = fio.read_railtoolkit_train(dump(mu, tmp_path / "local.yaml"))
    assert v.mass_kg == 88000.0 and v.rot_factor == 1.08 and v.brake_decel_m_s2 == 0.4253
    assert v.resistance == Composite(((Wende(3.0, 1.4, 0.0039, traction_mass_share=45333.0 / 68000.0), 68000.0),))
    # a JSON file of the same content is told apart by its content, not its suffix
    assert fastrail.load_vehicle(dump(mu, tmp_path / "local.json")) == v
    freight = copy.deepcopy(mu)
    freight["trains"][0]["formation"] = ["V90"] + ["Facs124"] * 10
    freight["vehicles"] = [
        {"id": "Facs124", "vehicle_type": "freight", "mass": 25.0, "load_limit": 59.0, "speed_limit": 100,
         "rotation_mass": 1.03, "base_resistance": 1.4, "air_resistance": 3.9},
        {"id": "V90", "vehicle_type": "traction unit", "mass": 80, "mass_traction": 80, "speed_limit": 80,
         "rotation_mass": 1.09, "base_resistance": 2.2, "air_resistance": 10,
         "tractive_effort": [[0.0, 186940], [80.0, 26980]]}]
    f = fio.read_railtoolkit_train(dump(freight, tmp_path / "freight.yaml"))
    assert f.brake_decel_m_s2 == 0.225 and f.speed_max_m_s == 80 / 3.6  # TrainRuns.jl's freight default
    assert f.mass_kg == 80000.0 + 840000.0
    assert force_n(f.resistance, None, 15.0) == pytest.approx(5461.127252 + 20900.732702639998, rel=1e-12)


def test_osrd_round_trip():
    expected = fastrail.TractiveEffortVehicle(
        mass_kg=160000.0, rot_factor=1.06, brake_decel_m_s2=0.6, resistance=Davis(2400.0, 40.0, 6.0),
        effort_curve=list(zip([0.0, 10.0, 20.0, 30.0, 44.44444444444444],
                              [160000.0, 160000.0, 100000.0, 66000.0, 45000.0])),
        speed_max_m_s=44.44444444444444, accel_max_m_s2=1.0, name="Example EMU")
    assert fio.read_osrd_rolling_stock(OSRD) == expected
    assert fastrail.load_vehicle(OSRD) == expected


def test_osrd_older_gamma_table(tmp_path):
    doc = example(OSRD)
    del doc["const_gamma"]
    doc["gamma"] = {"type": "CONST", "value": 0.6}
    assert fio.read_osrd_rolling_stock(dump(doc, tmp_path / "rs.json")) == fio.read_osrd_rolling_stock(OSRD)


def test_railtoolkit_path_round_trip():
    kmh = 1 / 3.6
    expected = fastrail.Track(
        stations_m=[0.0, 6000.0], names=["start", "end"], return_journey=False, name="Example path",
        speed_limits=[(0.0, 1500.0, 100 / 3.6), (1500.0, 3000.0, 120 / 3.6), (3000.0, 4200.0, 80 / 3.6),
                      (4200.0, 6000.0, 120 / 3.6)],
        gradients=[(1500.0, 3000.0, 4.0 / 1000), (3000.0, 4200.0, -2.5 / 1000)])
    assert track_fields(fio.read_railtoolkit_path(PATH)) == track_fields(expected)
    assert track_fields(fastrail.load_track(PATH)) == track_fields(expected)
    stops = fio.read_railtoolkit_path(PATH, stops="points_of_interest")
    assert stops.stations_m == (0.0, 2800.0, 6000.0) and stops.names == ("start", "halt", "terminus")
    assert kmh  # the reader divides km/h by 3.6, as written above


def test_ttobench_round_trip(tmp_path):
    expected = fastrail.Track(
        stations_m=[0.0, 3000.0, 7000.0], names=["stop 0", "stop 1", "stop 2"], return_journey=False,
        name="ttobench_line",
        speed_limits=[(0.0, 2500.0, 100 / 3.6), (2500.0, 3500.0, 80 / 3.6), (3500.0, 7000.0, 120 / 3.6)],
        gradients=[(1000.0, 2000.0, 6.0 * 0.001), (4000.0, 5500.0, -8.0 * 0.001)])
    assert track_fields(fio.read_ttobench_track(TTO)) == track_fields(expected)
    assert track_fields(fastrail.load_track(str(TTO))) == track_fields(expected)
    # other units: positions in km, speeds in m/s; and TTOBench v1.6's length instead of stops
    doc = example(TTO)
    doc["stops"] = {"unit": "km", "values": [0, 3, 7]}
    doc["speed limits"]["units"]["position"] = "km"
    doc["speed limits"]["values"] = [[0.0, 100 / 3.6], [2.5, 80 / 3.6], [3.5, 120 / 3.6]]
    doc["speed limits"]["units"]["velocity"] = "m/s"
    km = fio.read_ttobench_track(dump(doc, tmp_path / "km.json"))
    assert km.stations_m == expected.stations_m and km.speed_limits == expected.speed_limits
    v16 = example(TTO)
    del v16["stops"]
    v16["length"] = {"unit": "m", "value": 7000.0}
    assert fio.read_ttobench_track(dump(v16, tmp_path / "v16.json")).stations_m == (0.0, 7000.0)


def test_ttobench_curvatures_are_not_used_and_say_so(tmp_path):
    doc = example(TTO)
    doc["curvatures"] = {"units": {"position": "m", "radius at start": "m", "radius at end": "m"},
                         "values": [[0.0, "infinity", "infinity"], [1000.0, 800.0, 800.0]]}
    with pytest.warns(UserWarning, match="curvatures not used"):
        t = fio.read_ttobench_track(dump(doc, tmp_path / "curved.json"))
    assert t.speed_limits == fio.read_ttobench_track(TTO).speed_limits


def test_files_of_the_other_kind_are_refused():
    with pytest.raises(FastrailError, match="not a line: read it with load_vehicle"):
        fastrail.load_track(OSRD)
    with pytest.raises(FastrailError, match="not a vehicle: read it with load_track"):
        fastrail.load_vehicle(TTO)
    with pytest.raises(FastrailError, match="not a vehicle: read it with load_track"):
        fastrail.load_vehicle(PATH)


# ---------------------------------------------------------------- bad files


def _set(doc, keys, value):
    obj = doc
    for k in keys[:-1]:
        obj = obj[k]
    if value is _DELETE:
        del obj[keys[-1]]
    else:
        obj[keys[-1]] = value


_DELETE = object()
BAD = [
    # (example, keys, new value, words the message must hold)
    (TRAIN, ("vehicles", 0, "mass"), _DELETE, ["vehicles[0]", "missing key(s) mass"]),
    (TRAIN, ("vehicles", 0, "mass"), -84.0, ["vehicles[0].mass", "[t]"]),
    (TRAIN, ("vehicles", 1, "mass"), 45000.0, ["vehicles[1].mass", "[t]"]),  # kg instead of t
    (TRAIN, ("vehicles", 0, "a_braking"), 0.45, ["vehicles[0].a_braking", "[m/s^2]"]),
    (TRAIN, ("vehicles", 0, "tractive_effort"), [], ["vehicles[0].tractive_effort", "at least 1"]),
    (TRAIN, ("vehicles", 0, "tractive_effort", 2, 0), 20.0, ["tractive_effort[2][0]", "strictly increasing", "km/h"]),
    (TRAIN, ("vehicles", 0, "tractive_effort", 1, 1), -5.0, ["tractive_effort[1][1]", "[N]"]),
    (TRAIN, ("vehicles", 0, "mass_traction"), 90.0, ["vehicles[0].mass_traction", "exceeds"]),
    (TRAIN, ("vehicles", 0, "top_speed"), 160, ["vehicles[0]", "unknown key(s) top_speed"]),
    (TRAIN, ("vehicles", 0, "vehicle_type"), "locomotive", ["vehicles[0].vehicle_type", "traction unit"]),
    (TRAIN, ("trains", 0, "formation"), ["loco", "wagon"], ["formation", "'wagon'"]),
    (TRAIN, ("schema_version",), "2024.07", ["schema_version", "2022.05"]),
    (PATH, ("paths", 0, "characteristic_sections", 2, 0), 1000.0,
     ["characteristic_sections[2][0]", "strictly increasing", "m"]),
    (PATH, ("paths", 0, "characteristic_sections", 1, 1), 0, ["characteristic_sections[1][1]", "[km/h]"]),
    (PATH, ("paths", 0, "characteristic_sections", 1, 2), 250.0, ["characteristic_sections[1][2]", "[permille]"]),
    (PATH, ("paths", 0, "characteristic_sections"), [[0.0, 100, 0.0]], ["characteristic_sections", "at least 2"]),
    (PATH, ("paths", 0, "points_of_interest", 0, 2), "middle", ["points_of_interest[0][2]", "'front'"]),
    (PATH, ("paths", 0, "points_of_interest", 0, 0), 9000.0, ["points_of_interest[0][0]", "[m]"]),
    (OSRD, ("mass",), 160.0, ["mass", "[kg]"]),  # t instead of kg
    (OSRD, ("mass",), -160000.0, ["mass", "[kg]"]),
    (OSRD, ("const_gamma",), _DELETE, ["const_gamma", "[m/s^2]"]),
    (OSRD, ("gamma",), {"type": "CONST", "value": 0.9}, ["gamma.value", "contradicts const_gamma"]),
    (OSRD, ("rolling_resistance", "type"), "linear", ["rolling_resistance.type", "'davis'"]),
    (OSRD, ("rolling_resistance", "B"), -1.0, ["rolling_resistance.B", "[N s/m]"]),
    (OSRD, ("effort_curves", "modes", "15000V", "default_curve", "speeds"), [],
     ["default_curve.speeds", "at least 1"]),
    (OSRD, ("effort_curves", "modes", "15000V", "default_curve", "speeds", 2), 5.0,
     ["default_curve.speeds[2]", "strictly increasing", "m/s"]),
    (OSRD, ("effort_curves", "modes", "15000V", "default_curve", "max_efforts"), [1.0],
     ["default_curve", "same length"]),
    (OSRD, ("effort_curves", "default_mode"), "25000V", ["effort_curves.modes", "'25000V'"]),
    (OSRD, ("max_speed",), 160.0, ["max_speed", "[m/s]"]),  # km/h instead of m/s
    (TTO, ("speed limits", "values", 2, 0), 2000.0, ["speed limits.values[2][0]", "strictly increasing", "m"]),
    (TTO, ("speed limits", "units", "velocity"), "mph", ["speed limits.units.velocity", "'km/h'"]),
    (TTO, ("gradients", "units", "slope"), "percent", ["gradients.units.slope", "'permil'"]),
    (TTO, ("gradients", "values", 1, 1), 150.0, ["gradients.values[1][1]", "[permil]"]),
    (TTO, ("stops", "values", 0), 100.0, ["stops.values[0]", "at 0"]),
    (TTO, ("stops", "values", 2), 2000.0, ["stops.values[2]", "strictly increasing"]),
    (TTO, ("speed limits", "values", 1, 0), 7500.0, ["speed limits.values[1][0]", "before the end"]),
    (TTO, ("length",), {"unit": "m", "value": 8000.0}, ["length.value", "contradicts"]),
    (TTO, ("metadata",), _DELETE, ["missing key(s) metadata"]),
    (TTO, ("wind",), 3.0, ["unknown key(s) wind"]),
]


@pytest.mark.parametrize("src, keys, value, words", BAD, ids=[f"{s.stem}:{'.'.join(map(str, k))}"
                                                               for s, k, _, _ in BAD])
def test_bad_files_give_one_line_errors_naming_file_and_key(tmp_path, src, keys, value, words):
    doc = example(src)
    _set(doc, keys, value)
    bad = dump(doc, tmp_path / f"bad{src.suffix}")
    load = fastrail.load_vehicle if src in (TRAIN, OSRD) else fastrail.load_track
    with pytest.raises(FastrailError) as err:
        load(bad)
    msg = str(err.value)
    assert "\n" not in msg and str(bad) in msg, msg
    assert all(w in msg for w in words), msg


def test_unreadable_files(tmp_path):
    for name, text in (("broken.yaml", "trains: [\n  - {id: x"), ("broken.json", "{\"mass\": NaN}"),
                       ("broken2.json", "[[[[["), ("list.yaml", "- 1\n- 2\n")):
        p = tmp_path / name
        p.write_text(text)
        for load in (fastrail.load_vehicle, fastrail.load_track):
            with pytest.raises(FastrailError) as err:
                load(p)
            assert "\n" not in str(err.value) and str(p) in str(err.value)
    with pytest.raises(FastrailError, match="no such file"):
        fastrail.load_track(tmp_path / "missing.json")


def test_missing_extras_say_what_to_install(monkeypatch, time_journey):
    monkeypatch.setitem(sys.modules, "yaml", None)
    with pytest.raises(FastrailError, match=r'pip install "fastrail\[formats\]"') as err:
        fastrail.load_track(PATH)
    assert isinstance(err.value, ImportError)
    assert fio.read_ttobench_track(TTO).name == "ttobench_line"  # JSON needs no extra
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r'pip install "fastrail\[formats\]"'):
        time_journey.to_frame()


# ---------------------------------------------------------------- fuzz: only FastrailError


JSONISH = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**20) | st.floats(allow_nan=True) | st.text(max_size=8),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=12), kids, max_size=4),
    max_leaves=12)
READERS = [(TRAIN, railtoolkit.railtoolkit_train_from_dict), (PATH, railtoolkit.railtoolkit_path_from_dict),
           (OSRD, osrd.osrd_rolling_stock_from_dict), (TTO, ttobench.ttobench_track_from_dict)]
_DOCS = {src: example(src) for src, _ in READERS}


def _leaves(obj, prefix=()):
    out = [prefix]
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _leaves(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _leaves(v, prefix + (i,))
    return out


def _only_fastrail_errors(reader, doc):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            reader(doc, "fuzz")
        except FastrailError as exc:
            assert "\n" not in str(exc)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(which=st.integers(0, len(READERS) - 1), pick=st.integers(0, 10**6), value=JSONISH, delete=st.booleans())
def test_fuzz_mutated_examples(which, pick, value, delete):
    src, reader = READERS[which]
    doc = copy.deepcopy(_DOCS[src])
    leaves = _leaves(doc)[1:]
    keys = leaves[pick % len(leaves)]
    _set(doc, keys, _DELETE if delete and isinstance(keys[-1], str) else value)
    _only_fastrail_errors(reader, doc)


@settings(max_examples=150, deadline=None)
@given(which=st.integers(0, len(READERS) - 1), doc=JSONISH)
def test_fuzz_random_documents(which, doc):
    _only_fastrail_errors(READERS[which][1], doc)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(raw=st.binary(max_size=200) | st.text(max_size=200).map(str.encode), suffix=st.sampled_from([".yaml", ".json"]))
def test_fuzz_random_bytes(tmp_path, raw, suffix):
    p = tmp_path / f"fuzz{suffix}"
    p.write_bytes(raw)
    for load in (fio.read_vehicle_file, fio.read_track_file):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                load(p)
            except FastrailError as exc:
                assert "\n" not in str(exc)


# ---------------------------------------------------------------- CSV and data frames


@pytest.fixture(scope="module")
def time_journey():
    """A cheap journey: two subsections of a short line, dwell between them."""
    track = fastrail.Track(stations_m=[0.0, 1500.0, 3200.0], speed_limits=[(0.0, 3200.0, 25.0)],
                           gradients=[(500.0, 1200.0, 0.01)], dwell_s=[0.0, 30.0, 0.0], return_journey=False)
    return fastrail.time_optimal(simple_vehicle(), track, method="paper")


def test_raw_frame_is_the_trajectory(time_journey):
    sec = time_journey.sections[0]
    tr = sec.trajectory
    df = sec.to_frame()
    assert len(df) == len(tr)
    for field, col in (("t_s", "time_s"), ("s_m", "position_m"), ("v_m_s", "speed_m_s"), ("a_m_s2", "acceleration_m_s2"),
                       ("regime", "regime"), ("gear", "gear"), ("fuel_rate", "energy_rate_w"), ("dt_s", "step_s"),
                       ("traction_force_n", "traction_force_n")):
        np.testing.assert_array_equal(df[col].to_numpy(), getattr(tr, field))
    assert df["regime_name"].iloc[0] == "accelerate"


def test_csv_on_time_is_the_trajectory_at_the_steps(tmp_path, time_journey):
    sec = time_journey.sections[0]
    tr = sec.trajectory
    path = tmp_path / "sec.csv"
    sec.to_csv(path, step_s=1.0)
    got = tabular.read_csv(path)
    cols = tabular.section_columns(sec, step_s=1.0)
    for name, arr in cols.items():  # the CSV holds the columns exactly (floats round-trip)
        if name == "regime_name":
            assert list(got[name]) == list(arr)
        else:
            np.testing.assert_array_equal(got[name], arr.astype(float))
    whole = tr.dt_s == 1.0
    assert np.all(tr.t_s[whole] == np.round(tr.t_s[whole]))
    rows = tr.t_s[whole].astype(int)  # the kernel's 1 s steps start on whole seconds here
    for field, col in (("s_m", "position_m"), ("v_m_s", "speed_m_s"), ("a_m_s2", "acceleration_m_s2"),
                       ("regime", "regime"), ("traction_force_n", "traction_force_n")):
        np.testing.assert_array_equal(got[col][rows], getattr(tr, field)[whole])
    assert got["time_s"][-1] == tr.t_end_s and got["position_m"][-1] == tr.s_end_m
    assert got["speed_m_s"][-1] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_array_equal(got["time_s"][:-1], np.arange(got["time_s"].size - 1, dtype=float))


def test_resampling_on_distance(time_journey):
    sec = time_journey.sections[1]
    tr = sec.trajectory
    df = sec.to_frame(step_m=100.0)
    grid = np.append(np.arange(0.0, tr.s_end_m - 1e-6, 100.0), tr.s_end_m)
    np.testing.assert_array_equal(df["position_m"].to_numpy(), grid)
    s_knots = np.append(tr.s_m, tr.s_end_m)
    t_knots = np.append(tr.t_s, tr.t_end_s)
    assert np.all(np.diff(s_knots) > 0)
    np.testing.assert_allclose(df["time_s"].to_numpy(), np.interp(grid, s_knots, t_knots), rtol=1e-12, atol=1e-9)
    k = np.clip(np.searchsorted(s_knots, grid, side="right") - 1, 0, len(tr) - 1)
    np.testing.assert_array_equal(df["regime"].to_numpy(), tr.regime[k])  # step values: the step's own
    np.testing.assert_array_equal(df["braking_force_n"].to_numpy(), tr.braking_force_n[k])
    assert "step_s" not in df


def test_journey_table_stacks_sections_with_dwell(tmp_path, time_journey):
    df = time_journey.to_frame(step_s=5.0)
    assert set(df["section"]) == {0, 1}
    first = df[df["section"] == 1].iloc[0]
    s0 = time_journey.sections[0]
    assert first["journey_time_s"] == pytest.approx(s0.time_s + 30.0)
    assert first["journey_position_m"] == pytest.approx(s0.distance_m)
    path = tmp_path / "journey.csv"
    time_journey.to_csv(path, step_m=250.0)
    got = tabular.read_csv(path)
    np.testing.assert_array_equal(got["journey_position_m"],
                                  tabular.journey_columns(time_journey, step_m=250.0)["journey_position_m"])
    with pytest.raises(FastrailError, match="not both"):
        time_journey.to_csv(path, step_s=1.0, step_m=100.0)
    with pytest.raises(FastrailError, match=r"step_m must be a number > 0 \[m\]"):
        time_journey.to_csv(path, step_m=-1.0)
    with pytest.raises(FastrailError, match="does not exist"):
        time_journey.to_csv(tmp_path / "no" / "x.csv")


def test_cli_optimise_reads_formats_and_writes_csv(tmp_path, capsys):
    from fastrail.cli import main

    toml = tmp_path / "simple.toml"
    toml.write_text('kind = "simple"\n[vehicle]\nmass_kg = 80000.0\nrot_factor = 1.06\nforce_max_n = 90000.0\n'
                    'power_max_w = 600e3\nbrake_decel_m_s2 = 0.8\ndavis_a_n = 1500.0\ndavis_b_n_s_m = 30.0\n'
                    'davis_c_n_s2_m2 = 5.0\nefficiency = 0.85\nspeed_max_m_s = 40.0\n')
    out = tmp_path / "run.csv"
    assert main(["optimise", "--vehicle", str(toml), "--track", str(TTO), "--jobs", "1", "--csv", str(out),
                 "--step-m", "100"]) == 0
    assert "written to" in capsys.readouterr().out
    got = tabular.read_csv(out)
    assert set(got["section"]) == {0, 1} and got["position_m"][1] == 100.0
    # the tractive-effort vehicle of an OSRD file runs too
    assert main(["optimise", "--vehicle", str(OSRD), "--track", str(TTO), "--jobs", "1"]) == 0
    assert "fastrail: error:" not in capsys.readouterr().err
