"""Issue 16's two last items: the tractive-effort vehicle's efficiency map (``efficiency_map=``) and its
diesel with an engine fuel map (``fastrail.DieselTractiveEffortVehicle``).

Kernel == twin to 1e-9 (step loop and DP), a constant map == the constant efficiency to 1e-12, the
physics of the diesel (idle fuel, the fuel map along the run, litres), the energy-flow account closes,
the optimiser against the DP reference, every public path, the TOML example, and bad maps refused.
"""

import math
from pathlib import Path

import numpy as np
import pytest

import fastrail
from fastrail import EfficiencyMap, EngineFuelMap, FastrailError
from fastrail.kernels import section as kernel_section
from fastrail.kernels.pack import efficiency_map_table, pack_vehicle
from fastrail.studies.optimal_reference import DPGrid, build_problem, solve_compiled
from fastrail.testing.twin_dp import build_problem_reference, solve_reference
from fastrail.track import KMH
from test_tractive_effort import TE, assert_twin_matches, one_section, short_line, te_vehicle

PAPER = fastrail.SearchSettings(method="paper")  # the tests of the sweep machinery run the paper's method

EXAMPLES = Path(__file__).parents[1] / "examples"
NO_COAST = kernel_section.NO_COAST

# axes on uniform grids through 0 (the packed table is the map exactly); lower efficiency at low
# speed and at part load, as traction chains have (values assumed, not from a source)
EMAP = EfficiencyMap(speeds_m_s=(0.0, 10.0, 20.0, 30.0, 40.0), efforts_n=(0.0, 40e3, 80e3, 120e3),
                     efficiency=((0.55, 0.70, 0.74, 0.75), (0.62, 0.80, 0.83, 0.82), (0.66, 0.84, 0.86, 0.84),
                                 (0.68, 0.85, 0.86, 0.84), (0.68, 0.84, 0.85, 0.83)))
# an engine of 1.6 MW, about 205-210 g/kWh at the margin, 14 kg/h idling (assumed)
FUEL = EngineFuelMap(power_w=(0.0, 400e3, 800e3, 1200e3, 1600e3), fuel_kg_s=(0.0040, 0.0265, 0.0495, 0.0730, 0.0970))
TE_MAP = te_vehicle(efficiency=None, efficiency_map=EMAP)


def diesel(**changes):
    kw = dict(mass_kg=90e3, rot_factor=1.07, effort_curve=TE.effort_curve, brake_decel_m_s2=0.8,
              resistance=TE.resistance, efficiency=0.82, speed_max_m_s=44.0, engine=FUEL, aux_power_w=40e3)
    kw.update(changes)
    return fastrail.DieselTractiveEffortVehicle(**kw)


DIESEL = diesel()
DIESEL_MAP = diesel(efficiency=None, efficiency_map=EMAP, aux_power_w=0.0)
VEHICLES = [TE_MAP, DIESEL, DIESEL_MAP]
IDS = ["te-map", "diesel", "diesel-map"]


# ---------------------------------------------------------------------------------------------
# the map and its table


def test_packed_table_is_the_bilinear_map():
    rng = np.random.default_rng(16)
    v, f = rng.uniform(-5.0, 50.0, 400), rng.uniform(-1e4, 1.5e5, 400)
    packed = pack_vehicle(TE_MAP)
    from fastrail.testing.twin import UniformTable2

    table = UniformTable2.from_packed(packed)
    got = np.array([table(a, b) for a, b in zip(v, f)])
    np.testing.assert_allclose(got, EMAP.at(v, f), rtol=1e-12, atol=1e-12)
    # clamped: beyond the axes the edge values
    assert EMAP.at(100.0, 1e6) == 0.83 and EMAP.at(0.0, 0.0) == 0.55
    assert EMAP.at(5.0, 20e3) == pytest.approx(0.25 * (0.55 + 0.70 + 0.62 + 0.80), rel=1e-14)


def test_constant_map_equals_constant_efficiency():
    const = EfficiencyMap(speeds_m_s=(0.0, 15.0, 30.0), efforts_n=(0.0, 50e3, 100e3, 150e3),
                          efficiency=((0.82,) * 4,) * 3)
    tab = efficiency_map_table(const)[0]
    assert np.all(tab == 0.82)
    a, b = TE, te_vehicle(efficiency=None, efficiency_map=const)
    line = short_line()
    for x, y in ((fastrail.time_optimal(a, line, method="paper"), fastrail.time_optimal(b, line, method="paper")),
                 (fastrail.optimise(a, line, n_jobs=1, method="paper"), fastrail.optimise(b, line, n_jobs=1, method="paper")),
                 (fastrail.optimise(a, line, n_jobs=1, method="eco"), fastrail.optimise(b, line, n_jobs=1, method="eco"))):
        for s, t in zip(x.sections, y.sections):
            assert t.energy_j == pytest.approx(s.energy_j, rel=1e-12) and t.time_s == pytest.approx(s.time_s, rel=1e-12)
    da, db = diesel(), diesel(efficiency=None, efficiency_map=const)
    x, y = fastrail.optimise(da, line, n_jobs=1, method="paper"), fastrail.optimise(db, line, n_jobs=1, method="paper")
    assert y.fuel_l == pytest.approx(x.fuel_l, rel=1e-12) and y.time_s == pytest.approx(x.time_s, rel=1e-12)


def test_the_map_changes_the_energy_as_it_should():
    line = short_line()
    low = te_vehicle(efficiency=0.55)
    e_map = fastrail.time_optimal(TE_MAP, line, method="paper").energy_kwh
    assert fastrail.time_optimal(TE, line, method="paper").energy_kwh * 0.82 / 0.86 < e_map < fastrail.time_optimal(low, line, method="paper").energy_kwh


# ---------------------------------------------------------------------------------------------
# kernel == twin


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
@pytest.mark.parametrize("p_va, s_cr, q", [(1.0, 1e9, 1.0), (0.8, 3500.0, 1.0), (0.6, 1200.0, 0.6)])
def test_twin_matches_kernel(vehicle, p_va, s_cr, q):
    sec = one_section(5200.0, ((None, 2500.0, 120.0), (2500.0, 3600.0, 60.0), (3600.0, None, 100.0)),
                      gradients=[(500.0, 1800.0, 0.012), (3000.0, 4500.0, -0.01)])
    kernel, record = assert_twin_matches(vehicle, sec, p_va, min(s_cr, sec.length_m), q)
    assert kernel.status == 0 and kernel.cost > 0.0


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_dp_kernel_equals_twin(vehicle):
    track = fastrail.Track(stations_m=[0.0, 900.0],
                           speed_limits=[(0.0, 430.0, 60 * KMH), (430.0, 600.0, 40 * KMH), (600.0, 900.0, 70 * KMH)],
                           gradients=[(100.0, 470.0, 0.01), (470.0, 800.0, -0.015)], return_journey=False)
    sec, grid = track.sections[0], DPGrid(ds_m=60.0, da_m_s2=0.05)
    p_k, p_t = build_problem(vehicle, sec, grid), build_problem_reference(vehicle, sec, grid)
    scale = 1e5 if vehicle.cost_is_energy else 0.02
    for lam in (0.0, scale, 5 * scale):
        ck, fk, tk, nk = solve_compiled(p_k, lam)
        ct, ft, tt, nt = solve_reference(p_t, lam)
        assert math.isfinite(ck)
        assert ck == pytest.approx(ct, rel=1e-9, abs=1e-9) and fk == pytest.approx(ft, rel=1e-9, abs=1e-9)
        assert tk == pytest.approx(tt, rel=1e-9)
        np.testing.assert_array_equal(nk, nt)


# ---------------------------------------------------------------------------------------------
# physics of the diesel


def test_diesel_fuel_idle_floor_litres_and_the_fuel_map_along_the_run():
    line = short_line()
    fast, best = fastrail.time_optimal(DIESEL, line, method="paper"), fastrail.optimise(DIESEL, line, reserve=0.10, n_jobs=1, method="paper")
    for j in (fast, best):
        assert j.fuel_l == pytest.approx(j.fuel_kg / DIESEL.fuel_density_kg_l, rel=1e-12) and j.fuel_kg > 0.0
        assert j.energy_kwh == pytest.approx(j.fuel_kg * FUEL.fuel_lhv_j_kg / 3.6e6, rel=1e-12)
        for s in j.sections:
            assert s.fuel_kg >= FUEL.idle_fuel_kg_s * s.time_s
            assert s.fuel_l == pytest.approx(s.fuel_kg / 0.835, rel=1e-12)
    assert best.fuel_l < fast.fuel_l  # the optimiser minimises fuel
    # standing: the engine drives the auxiliaries, from the fuel map
    assert best.dwell_fuel_kg == pytest.approx(FUEL.fuel_rate_kg_s(40e3) * 30.0, rel=1e-3)
    # each one-phase step burns the map's rate at wheel power / efficiency + auxiliaries
    tr = fast.sections[0].trajectory
    v_mean = tr.ds_m / tr.dt_s
    p_eng = np.where(tr.traction_force_n > 0.0, tr.traction_force_n * v_mean / 0.82, 0.0) + 40e3
    rate = FUEL.fuel_rate_kg_s(p_eng)
    # the packed table samples the map on 801 nodes: equal where the step is one phase
    close = np.isclose(tr.fuel_rate, rate, rtol=2e-3)
    assert close.mean() > 0.9


@pytest.mark.parametrize("vehicle", [TE_MAP, DIESEL, DIESEL_MAP], ids=IDS)
def test_energy_flow_closes(vehicle, tmp_path):
    best = fastrail.optimise(vehicle, short_line(), reserve=0.10, n_jobs=1, method="paper")
    best.to_hdf5(tmp_path / "j.h5")
    flow = fastrail.read_hdf5(tmp_path / "j.h5").energy_flow()  # the vehicle rebuilt from its JSON
    assert flow.vehicle_kind == ("simple" if vehicle.cost_is_energy else "diesel-tractive-effort")
    res = flow.residuals()
    block = "energy -> wheel (% of the energy in)"
    if vehicle is TE_MAP:
        # the account evaluates the map per recorded step (its mean speed and force), the kernel per
        # phase: steps split by an event differ by the map's curvature (0.04 % here)
        kwh, pct = res.pop(block)
        assert abs(pct) < 0.1
    assert all(abs(kwh) < 1e-6 for kwh, _ in res.values())
    assert flow["traction_loss"] > 0.0
    if not vehicle.cost_is_energy:
        assert flow["engine_loss"] > 0.0
        assert flow["fuel"] == pytest.approx(best.fuel_kg * FUEL.fuel_lhv_j_kg / 3.6e6, rel=1e-9)


# ---------------------------------------------------------------------------------------------
# every path


@pytest.mark.parametrize("vehicle", [TE_MAP, DIESEL_MAP], ids=["te-map", "diesel-map"])
def test_optimise_against_the_dp_reference(vehicle):
    line = short_line()
    best = fastrail.optimise(vehicle, line, n_jobs=1, method="paper")
    target = best.sections[0].time_s
    r = fastrail.optimal_reference(vehicle, line, 0, target, refine=False)
    assert r.time_s <= target + 0.1
    if vehicle.cost_is_energy:
        assert r.fuel_kg == 0.0
        gap = (best.sections[0].energy_j - r.energy_j) / r.energy_j
    else:
        assert r.fuel_kg > 0.0
        gap = (best.sections[0].fuel_kg - r.fuel_kg) / r.fuel_kg
    assert -0.03 < gap < 0.10  # the tolerance of the constant-efficiency vehicle's test


def test_sweep_compare_and_plot(tmp_path):
    line = short_line()
    fastrail.sweep(DIESEL_MAP, line, {"reserve": [0.05, 0.10], "vehicle.aux_power_w": [0.0, 40e3]},
                   store=tmp_path / "s.h5", n_jobs=1, progress=False, settings=PAPER)
    table = fastrail.read_sweep(tmp_path / "s.h5")
    assert len(table) == 4 and np.all(table["fuel_l"] > 0.0)
    cmp = fastrail.compare(line, [TE_MAP, DIESEL_MAP], n_jobs=1, method="paper")
    assert cmp.rows[0].energy_kwh > 0.0 and cmp.rows[0].fuel_l == 0.0
    assert cmp.rows[1].fuel_l > 0.0 and cmp.rows[1].grid_kwh == 0.0
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from fastrail import plot

    for v in (TE_MAP, DIESEL_MAP):
        plot.plot_journey(fastrail.time_optimal(v, line, method="paper"), out=tmp_path / f"{v.kind}.png")
        assert (tmp_path / f"{v.kind}.png").stat().st_size > 0


def test_toml_example_loads_as_built_in_python():
    veh = fastrail.load_vehicle(EXAMPLES / "diesel_tractive_effort.toml")
    assert isinstance(veh, fastrail.DieselTractiveEffortVehicle)
    assert veh.efficiency is None and isinstance(veh.efficiency_map, EfficiencyMap)
    assert veh.engine.power_w[0] == 0.0 and veh.cost_is_energy is False
    j = fastrail.optimise(veh, short_line(), n_jobs=1, method="paper")
    assert j.fuel_l > 0.0


# ---------------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize("changes, match", [
    (dict(efficiency_map=EMAP), r"efficiency = 0.82 and efficiency_map are exclusive"),
    (dict(efficiency=None, efficiency_map=dict(speeds_m_s=[0, 20, 10], efforts_n=[0], efficiency=[[1], [1], [1]])),
     r"efficiency_map.speeds_m_s must be strictly increasing"),
    (dict(efficiency=None, efficiency_map=dict(speeds_m_s=[0, 10], efforts_n=[0, 1e4], efficiency=[[0.8, 0.8]])),
     r"efficiency_map.efficiency must be 2 rows"),
    (dict(efficiency=None, efficiency_map=dict(speeds_m_s=[0, 10], efforts_n=[0, 1e4], efficiency=[[0.8], [0.8]])),
     r"efficiency_map.efficiency\[0\] must hold 2 values"),
    (dict(efficiency=None, efficiency_map=dict(speeds_m_s=[0], efforts_n=[0], efficiency=[[1.2]])),
     r"efficiency_map.efficiency\[0\]\[0\] = 1.2 is outside the allowed range \[0.01, 1\]"),
    (dict(efficiency=None, efficiency_map=dict(speeds_m_s=[0], efforts_n=[-5], efficiency=[[0.8]])),
     r"efficiency_map.efforts_n\[0\] = -5 is outside"),
    (dict(efficiency=None, efficiency_map=dict(speeds=[0], efforts_n=[0], efficiency=[[0.8]])),
     r"efficiency_map has no field \['speeds'\]"),
    (dict(efficiency=None, efficiency_map=[[0.8]]), r"efficiency_map must be a fastrail.EfficiencyMap"),
])
def test_bad_efficiency_maps(changes, match):
    with pytest.raises(FastrailError, match=match):
        te_vehicle(**changes)


@pytest.mark.parametrize("engine, match", [
    (None, r"engine must be a fastrail.EngineFuelMap"),
    (dict(power_w=[10e3, 100e3], fuel_kg_s=[0.001, 0.01]), r"engine.power_w must start at 0 W"),
    (dict(power_w=[0.0, 100e3], fuel_kg_s=[0.001]), r"engine.fuel_kg_s must hold 2 values"),
    (dict(power_w=[0.0, 100e3], fuel_kg_s=[0.01, 0.005]), r"engine.fuel_kg_s must rise with power"),
    (dict(power_w=[0.0, 100e3], fuel_kg_s=[0.0, 0.005]), r"engine.fuel_kg_s\[0\] = 0 is outside"),
    (dict(power_w=[0.0, 100e3, 50e3], fuel_kg_s=[0.001, 0.005, 0.004]), r"engine.power_w must be strictly"),
    (dict(power_w=[0.0, 100e3], fuel_kg_s=[0.001, 0.005], fuel_lhv_j_kg=1.0), r"engine.fuel_lhv_j_kg = 1"),
    (dict(power_w=[0.0, 100e3], fuel_g_s=[1, 5]), r"engine has no field \['fuel_g_s'\]"),
])
def test_bad_fuel_maps(engine, match):
    with pytest.raises(FastrailError, match=match):
        diesel(engine=engine)


def test_diesel_refuses_regeneration():
    with pytest.raises(FastrailError, match=r"regen_fraction = 0.5 must be 0"):
        diesel(regen_fraction=0.5)
