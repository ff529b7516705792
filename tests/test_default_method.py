"""The eco regime family is the default (issue 14, item 2 and 3); the paper's method stays as
``method="paper"``, and every study runs with either.

Checked here: what ``SearchSettings`` and the API's ``braking``/``method`` arguments resolve to and the
errors of a contradiction; ``optimise``, ``allocate_time``, ``compare``, ``sweep`` and the CLI take the eco
family by default; every study -- running times, arrival windows, the optimal allocation, Hybrid 1 and 2,
ECMS, the electric, battery-electric and diesel-electric vehicles -- runs with it, meets its times and keeps
the physics invariants; per subsection it is never more than the paper's method at the same running
times; a sweep's ``method`` path stores its code and equals case-by-case runs.
"""

import json

import numpy as np
import pytest

import fastrail
from fastrail.cli.main import main
from fastrail.errors import FastrailError
from fastrail.kernels.pack import max_steps_for, pack_vehicle
from fastrail.kernels.pack_braking import packed_section
from fastrail.kernels.section import run
from fastrail.solve.journey import section_plans, slowest_time
from fastrail.solve.inputs import METHODS, PAPER_SETTINGS
from fastrail.track import KMH

from conftest import simple_vehicle
from invariants import check_section
from test_regimes import CHARGING_OVER_FULL_LOAD

TOL = fastrail.SearchSettings().time_tol_s
# 2 km with a 60 km/h drop and a 2 % descent, and back: short enough for every vehicle kind
LINE = fastrail.Track(stations_m=[0.0, 1800.0, 3600.0],
                      speed_limits=[(0, 1200, 100 * KMH), (1200, 1700, 60 * KMH), (1700, 3600, 100 * KMH)],
                      gradients=[(2200, 3000, -0.02)], dwell_s=30.0, return_journey=False)


def test_the_settings_resolve_the_method_and_its_braking():
    assert (fastrail.SearchSettings().method, fastrail.SearchSettings().braking) == ("eco", "curve")
    assert (PAPER_SETTINGS.method, PAPER_SETTINGS.braking) == ("paper", "paper")
    # braking="paper" alone is the paper's method (the eco family never brakes at a constant deceleration)
    assert fastrail.SearchSettings(braking="paper").method == "paper"
    assert fastrail.SearchSettings(braking="curve").method == "eco"
    assert fastrail.SearchSettings(method="paper", braking="curve").plan == "curve"
    with pytest.raises(FastrailError, match=r"settings.braking = 'paper' is the paper method's"):
        fastrail.SearchSettings(method="eco", braking="paper")
    with pytest.raises(FastrailError, match="settings.method must be one of 'paper', 'eco'"):
        fastrail.SearchSettings(method="mareco")
    eco = fastrail.SearchSettings(p_tol=1e-5)
    assert eco.choose(method="paper") == fastrail.SearchSettings(p_tol=1e-5, method="paper")
    assert eco.choose(braking="paper").plan == "paper" and eco.choose(braking="curve").plan == "eco"
    assert eco.choose() is eco
    with pytest.raises(FastrailError, match="method must be one of"):
        eco.choose(method="fast")
    for plan in ("eco", "eco-drops", "curve", "paper"):
        assert eco.for_plan(plan).plan == plan and eco.for_plan(plan).p_tol == 1e-5


def test_optimise_and_time_optimal_default_to_the_eco_family():
    vehicle = simple_vehicle()
    default = fastrail.optimise(vehicle, LINE, n_jobs=1)
    eco = fastrail.optimise(vehicle, LINE, n_jobs=1, method="eco")
    paper = fastrail.optimise(vehicle, LINE, n_jobs=1, method="paper")
    assert default.settings["method"] == "eco" and paper.settings["method"] == "paper"
    # which of the eco family's variants ran each subsection; the paper's records stay as they were
    assert len(default.settings["plans"]) == 2 and set(default.settings["plans"]) <= {"eco", "eco-drops", "curve"}
    assert "plans" not in paper.settings
    assert [s.energy_kwh for s in default.sections] == [s.energy_kwh for s in eco.sections]
    # the reserve is on the eco family's minimum times: the curve method's
    fastest = fastrail.time_optimal(vehicle, LINE)
    assert fastest.time_s == fastrail.time_optimal(vehicle, LINE, braking="curve", method="paper").time_s
    assert fastest.time_s != fastrail.time_optimal(vehicle, LINE, method="paper").time_s
    for sec, f in zip(default.sections, fastest.sections):
        assert sec.target_time_s == pytest.approx(1.1 * f.time_s, rel=1e-12)


def test_at_the_paper_methods_times_eco_is_never_more():
    """Per subsection, at the running times of the paper's journey, the default never costs more than
    the paper's method (it takes the paper's family where that is cheaper, e.g. a hybrid's gentler
    braking that the M/G takes more of)."""
    for vehicle in (simple_vehicle(), fastrail.load_vehicle("vt642")):
        paper = fastrail.optimise(vehicle, LINE, n_jobs=1, method="paper")
        eco = fastrail.optimise(vehicle, LINE, n_jobs=1, running_times_s=[s.target_time_s for s in paper.sections])
        for p, e in zip(paper.sections, eco.sections):
            assert abs(e.time_s - p.target_time_s) <= TOL
            assert e.energy_kwh <= p.energy_kwh * (1 + 1e-12)


STUDIES = {
    "running times": ("vt642", dict(running_times_s=[135.0, 150.0])),
    "arrival window": ("simple", dict(allocation="optimal", windows=[(0, None, 140.0)])),
    "optimal allocation": ("vt642", dict(allocation="optimal")),
    "total time": ("simple", dict(total_time_s=300.0)),
    "hybrid 1": ("vt642-hybrid", {}),
    "hybrid 2": ("vt642-hybrid", dict(optimise_braking=True)),
    "ecms": ("vt642-hybrid", dict(strategy="ecms")),
    "ecms per journey": ("vt642-hybrid", dict(strategy="ecms", soc_balance="journey")),
    "electric": ("mireo-2", {}),
    "battery-electric": ("mireo-plus-b", {}),
}


@pytest.mark.parametrize("study", [pytest.param(s, marks=CHARGING_OVER_FULL_LOAD) if s == "hybrid 1" else s
                                   for s in STUDIES])
def test_every_study_runs_with_the_eco_family(study):
    name, kwargs = STUDIES[study]
    vehicle = simple_vehicle() if name == "simple" else fastrail.load_vehicle(name)
    journey = fastrail.optimise(vehicle, LINE, n_jobs=2, **kwargs)
    assert journey.settings["method"] == "eco"
    for sec, res in zip(LINE.sections, journey.sections):
        check_section(vehicle, sec, res, target=res.target_time_s, curves=True)
    if "windows" in kwargs:
        assert journey.sections[0].time_s <= 140.0 + TOL
    if "total_time_s" in kwargs:
        assert journey.running_time_s == pytest.approx(300.0, abs=2 * TOL)
    if "running_times_s" in kwargs:
        assert [s.time_s for s in journey.sections] == pytest.approx([135.0, 150.0], abs=TOL)
    if vehicle.hybrid_active and kwargs.get("soc_balance") != "journey":
        for res in journey.sections:
            assert abs(res.soc_end - res.soc_start) <= fastrail.SearchSettings().soc_tol


def test_the_slowest_time_is_the_slowest_variant_the_eco_family_may_run():
    """Rolling freely down a steep descent the eco family's own slowest run is far faster than the paper
    family's on the curves, which ``eco_fallback`` runs where the eco family cannot: the slowest time
    of the default settings is the slower of the two, a reserve stretches up to it and a running time
    between the two is met (they were capped at, and refused above, the eco family's own 41 s)."""
    vehicle = fastrail.load_vehicle("vt642")
    track = fastrail.Track(stations_m=[0.0, 100.0], speed_limits=[(0, 100, 10 * KMH)],
                           gradients=[(0, 50, -0.03125)], return_journey=False)
    sec = track.sections[0]
    settings = fastrail.SearchSettings()
    planner = vehicle.planning_vehicle()
    eco = run(pack_vehicle(planner), packed_section(sec, planner, "eco", 1.0), sec.length_m, settings.p_floor,
              0.0, 1.0, 0.0, 0.5, max_steps_for(sec))[1]
    curve = slowest_time(vehicle, sec, settings=fastrail.SearchSettings(method="paper", braking="curve"))
    assert eco < 45.0 < curve
    own = fastrail.SearchSettings(coast_descents=False)
    assert section_plans(vehicle, sec, settings) == ["eco", "eco-drops", "curve"]
    assert section_plans(vehicle, sec, PAPER_SETTINGS) == ["paper"]
    assert section_plans(vehicle, sec, own) == ["eco-drops", "curve"]
    slowest = slowest_time(vehicle, sec)
    assert slowest == pytest.approx(curve, abs=1e-9) and slowest > 70.0
    fast = fastrail.time_optimal(vehicle, track).sections[0].time_s
    reserve = fastrail.optimise(vehicle, track, reserve=1.0, n_jobs=1)
    assert 2.0 * fast > slowest and reserve.sections[0].time_s == pytest.approx(slowest, abs=TOL)
    target = 0.5 * (45.0 + slowest)
    timed = fastrail.optimise(vehicle, track, running_times_s=[target], n_jobs=1)
    assert timed.sections[0].time_s == pytest.approx(target, abs=TOL)
    for result, t in ((reserve, slowest), (timed, target)):
        check_section(vehicle, sec, result.sections[0], target=t, curves=True)
    with pytest.raises(fastrail.InfeasibleError, match=rf"above the maximum running time {slowest:.2f} s"):
        fastrail.optimise(vehicle, track, running_times_s=[slowest + 1.0], n_jobs=1)


def test_allocate_time_and_compare_take_the_method():
    vehicle = simple_vehicle()
    alloc = fastrail.allocate_time(vehicle, LINE, n_jobs=1)
    assert alloc.optimal.settings["method"] == "eco"
    paper = fastrail.allocate_time(vehicle, LINE, n_jobs=1, method="paper")
    assert paper.optimal.settings["method"] == "paper"
    cmp = fastrail.compare(LINE, ["vt642", "mireo-2"], n_jobs=1)
    assert cmp.method == "eco" and all(r.journey.settings["method"] == "eco" for r in cmp.rows)
    assert fastrail.compare(LINE, ["vt642"], n_jobs=1, method="paper").method == "paper"


def test_a_method_sweep_stores_its_code_and_equals_case_by_case(tmp_path):
    vehicle = fastrail.load_vehicle("vt642")
    res = fastrail.sweep(vehicle, LINE, {"method": ["paper", "eco"], "reserve": [0.1]}, store=tmp_path / "m.h5",
                         n_jobs=1, progress=False)
    assert res.ran == 2 and not res.failed
    table = fastrail.read_sweep(tmp_path / "m.h5")
    assert sorted(table["method"]) == [METHODS.index("paper"), METHODS.index("eco")]
    for row in table:
        one = fastrail.optimise(vehicle, LINE, n_jobs=1, method=METHODS[int(row["method"])])
        assert row["fuel_l"] == pytest.approx(one.fuel_l, rel=1e-12)
    with pytest.raises(FastrailError, match="method must be one of 'paper', 'eco'"):
        fastrail.sweep(vehicle, LINE, {"method": ["mareco"]}, store=tmp_path / "x.h5", progress=False)


def test_the_cli_defaults_to_eco_and_takes_the_paper_method(tmp_path, capsys):
    line = tmp_path / "line.toml"
    line.write_text('kind = "track"\nname = "two"\n[line]\nstations_m = [0.0, 1800.0]\nreturn_journey = false\n'
                    '[speed_limits]\nforth_kmh = [[0.0, 1800.0, 100.0]]\n')
    out = {}
    for args in ([], ["--method", "paper"], ["--braking", "paper"]):
        js = tmp_path / f"{len(args)}{''.join(args)}.json"
        assert main(["optimise", "--track", str(line), "--jobs", "1", "--json", str(js), *args]) == 0
        out[tuple(args)] = json.loads(js.read_text())["fuel-optimised"]
    assert "eco regime family" in capsys.readouterr().out
    assert out[()]["settings"]["method"] == "eco"
    assert out[("--method", "paper")] == out[("--braking", "paper")]
    assert out[("--method", "paper")]["settings"]["method"] == "paper"
    with pytest.raises(SystemExit):
        main(["optimise", "--method", "mareco"])
    assert "invalid choice: 'mareco'" in capsys.readouterr().err
    assert main(["optimise", "--track", str(line), "--jobs", "1", "--method", "eco", "--braking", "paper"]) == 2
    assert "the eco family brakes along the braking curves" in capsys.readouterr().err


def test_the_paper_command_keeps_the_papers_method():
    """Tables I and II are the paper's method bit for bit; the eco row runs the same timetable."""
    from fastrail.studies import paper_runs as pr

    vehicle, track = fastrail.load_vehicle("vt642"), fastrail.load_track("maintalbahn")
    paper = fastrail.optimise(vehicle, track, reserve=pr.RESERVE, settings=PAPER_SETTINGS)
    eco = pr.beyond_eco(2)["eco"]
    assert eco.settings["method"] == "eco" and len(eco.settings["plans"]) == 26
    assert pr.plans_note(eco).startswith("subsections: ")
    assert [s.target_time_s for s in eco.sections] == [s.target_time_s for s in paper.sections]
    assert eco.fuel_l <= paper.fuel_l
    assert np.isclose(eco.time_s, paper.time_s, atol=len(paper.sections) * TOL)
