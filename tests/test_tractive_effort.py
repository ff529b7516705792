"""The tractive-effort vehicle (``fastrail.TractiveEffortVehicle``) on every path.

Kernel == twin to 1e-9 (the step loop, the DP), the effort table is the curve, the simple kinds keep
their neutral table, every public path runs it (time-optimal, optimise, sweep, compare, DP reference,
HDF5 and the energy flow, plots), and the cross-check of issue 16: the FBS curve of the DB 642 against
an independent ODE integration (``te_oracle.py``) and against the hydro-mechanic VT642.
"""

import math
from pathlib import Path

import numpy as np
import pytest

import fastrail
from fastrail.kernels import layout as L
from fastrail.kernels import section as kernel_section
from fastrail.kernels.codes import ACCEL, BRAKE, COAST, OK
from fastrail.kernels.dp import traction_envelope
from fastrail.kernels.pack import effort_table, max_steps_for, pack_section, pack_vehicle
from fastrail.kernels.params import EFFORT_NONE_N, RunTotals, family_name
from fastrail.results import TRAJECTORY_FIELDS
from fastrail.studies.optimal_reference import DPGrid, build_problem, solve_compiled
from fastrail.testing import twin as ref
from fastrail.testing.twin_dp import build_problem_reference, solve_reference
from fastrail.track import KMH
from fastrail.vehicles.resistance import Davis, Wende
from conftest import simple_vehicle
from te_oracle import minimum_running_time_s

PAPER = fastrail.SearchSettings(method="paper")  # the tests of the sweep machinery run the paper's method

RTOL = 1e-9
ATOL = 1e-9
NO_COAST = kernel_section.NO_COAST
DATA = Path(__file__).parent / "data"


def te_vehicle(curve=None, **changes):
    """Points on a 1 m/s grid (the table is the curve exactly), a kink where the power limit starts."""
    curve = curve or [(0.0, 120e3), (5.0, 118e3), (12.0, 100e3), (20.0, 60e3), (30.0, 40e3), (44.0, 27e3)]
    kw = dict(mass_kg=90e3, rot_factor=1.07, effort_curve=curve, brake_decel_m_s2=0.8,
              resistance=Davis(1600.0, 25.0, 5.5), efficiency=0.82, regen_fraction=0.0, speed_max_m_s=44.0)
    kw.update(changes)
    return fastrail.TractiveEffortVehicle(**kw)


TE = te_vehicle()
TE_REGEN = te_vehicle(regen_fraction=0.6)
# points off every coarse grid: sampled at 4000 intervals; a comfort limit; a curve from a Wende law
TE_OFF_GRID = te_vehicle([(0.7, 95e3), (3.3, 96e3), (10.71, 90e3), (17.9, 55e3), (41.3, 22e3)],
                         resistance=Wende(1.5, 1.2, 4.0, 0.6), accel_max_m_s2=0.7)
VEHICLES = [TE, TE_REGEN, TE_OFF_GRID]
IDS = ["te", "te-regen", "te-off-grid"]


def fbs_db642_curve():
    rows = [ln.split(",") for ln in (DATA / "fbs_db642_tractive_effort.csv").read_text().splitlines()
            if ln[:1].isdigit()]
    return [(float(v) * KMH, float(f)) for v, f in rows]


def one_section(length_m, limits_kmh=((None, None, 100.0),), gradients=()):
    limits = [(0.0 if a is None else a, length_m if b is None else b, v * KMH) for a, b, v in limits_kmh]
    return fastrail.Track(stations_m=[0.0, length_m], speed_limits=limits, gradients=gradients,
                          return_journey=False).sections[0]


def short_line():
    return fastrail.Track(stations_m=[0.0, 3000.0, 7000.0],
                          speed_limits=[(0.0, 2000.0, 100 * KMH), (2000.0, 3500.0, 70 * KMH),
                                        (3500.0, 7000.0, 120 * KMH)],
                          gradients=[(800.0, 2200.0, 0.01), (4000.0, 6000.0, -0.008)], dwell_s=30.0,
                          return_journey=False, name="te-short")


def assert_twin_matches(vehicle, section, p_va, s_cr, q=1.0):
    n = max_steps_for(section)
    rec = np.zeros((L.NREC, n))
    kernel = kernel_section.simulate(pack_vehicle(vehicle), pack_section(section), section.length_m, p_va, s_cr, q,
                                     0.0, 0.5, n, rec)
    rec = rec[:, :kernel.steps]
    totals, record = ref.simulate_reference(vehicle, section, p_va, s_cr, q, None, 0.0, 0.5)
    assert (totals.status, totals.steps) == (kernel.status, kernel.steps)
    for name in RunTotals._fields:
        np.testing.assert_allclose(getattr(totals, name), getattr(kernel, name), rtol=RTOL, atol=ATOL, err_msg=name)
    assert sorted(record) == sorted(TRAJECTORY_FIELDS)
    for name, (row, _) in TRAJECTORY_FIELDS.items():
        np.testing.assert_allclose(record[name], rec[row], rtol=RTOL, atol=ATOL, err_msg=name)
    return kernel, record


# ---------------------------------------------------------------------------------------------
# the table and the neutral table


def test_effort_table_is_the_curve_on_a_grid_through_its_points():
    tab, inv = effort_table(TE.effort_speeds_m_s, TE.effort_forces_n)
    assert tab.size == 45 and inv == pytest.approx(1.0)  # 1 m/s: every point a node
    v = np.linspace(0.0, 60.0, 2001)
    np.testing.assert_allclose(traction_envelope(pack_vehicle(TE), v), TE.force_max_n(v), rtol=1e-12)
    curve = fbs_db642_curve()
    tab, inv = effort_table([p[0] for p in curve], [p[1] for p in curve])
    assert tab.size == len(curve) and list(tab) == [p[1] for p in curve]  # the points themselves


def test_effort_table_off_grid_is_close():
    veh = pack_vehicle(TE_OFF_GRID)
    assert veh.effort_force_n.size == 4001
    v = np.linspace(0.0, 50.0, 5001)
    # below a quarter of the largest slope change x the step
    np.testing.assert_allclose(traction_envelope(veh, v), TE_OFF_GRID.force_max_n(v), rtol=0.0, atol=20.0)


@pytest.mark.parametrize("vehicle", [simple_vehicle(), fastrail.load_vehicle("mireo-2")], ids=["simple", "electric"])
def test_the_simple_kinds_keep_their_caps_bit_for_bit(vehicle):
    veh = pack_vehicle(vehicle)
    assert list(veh.effort_force_n) == [EFFORT_NONE_N] * 2
    v = np.linspace(0.0, 60.0, 601)
    f, p = veh.drive.force_max_n, veh.drive.power_max_w
    expect = np.where((v > 0.0) & (p < f * v), p / np.where(v > 0.0, v, 1.0), f)
    assert np.array_equal(traction_envelope(veh, v), expect)


def test_packing_refuses_nothing_and_names_the_family():
    veh = pack_vehicle(TE)
    assert type(veh).__name__ == "SimpleEffortParams" and family_name(veh) == "simple"
    assert type(pack_vehicle(simple_vehicle())).__name__ == "SimpleParams"
    assert veh.drive.power_max_w == math.inf and veh.drive.force_max_n == 120e3
    assert veh.body.res_const_n == TE.davis_a_n and veh.drive.efficiency == TE.efficiency


# ---------------------------------------------------------------------------------------------
# kernel == twin, step by step


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_twin_time_optimal_on_a_graded_line(vehicle):
    section = one_section(9000.0, ((0.0, 3000.0, 120.0), (3000.0, 4500.0, 60.0), (4500.0, 9000.0, 140.0)),
                          gradients=[(1000.0, 2500.0, 0.015), (5000.0, 7500.0, -0.012)])
    totals, record = assert_twin_matches(vehicle, section, 1.0, NO_COAST)
    assert totals.status == OK and BRAKE in record["regime"]
    # the effort curve binds while accelerating at full effort (within the comfort limit)
    acc = (record["regime"] == ACCEL) & (record["a_m_s2"] < vehicle.accel_max_m_s2 - 1e-6) & (record["v_m_s"] > 1.0)
    assert acc.any()
    limit = vehicle.force_max_n(record["v_m_s"][acc])
    assert np.all(record["traction_force_n"][acc] <= limit * (1.0 + 1e-9) + 1e-6)


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
@pytest.mark.parametrize("p_va, s_cr, q", [(0.8, 3500.0, 1.0), (0.6, 1200.0, 0.6)])
def test_twin_coasting_and_soft_braking(vehicle, p_va, s_cr, q):
    section = one_section(6000.0, ((0.0, 2500.0, 110.0), (2500.0, 6000.0, 90.0)),
                          gradients=[(500.0, 1500.0, 0.02), (3000.0, 5000.0, -0.02)])
    totals, record = assert_twin_matches(vehicle, section, p_va, s_cr, q)
    assert totals.status == OK and COAST in record["regime"]


def test_twin_comfort_limit_binds():
    _, record = assert_twin_matches(TE_OFF_GRID, one_section(2000.0), 1.0, NO_COAST)
    assert np.any(np.isclose(record["a_m_s2"], 0.7, rtol=1e-9))


def test_twin_fbs_db642():
    vehicle = te_vehicle(fbs_db642_curve(), mass_kg=88e3, rot_factor=1.08, speed_max_m_s=120 * KMH)
    assert_twin_matches(vehicle, one_section(7000.0, ((None, None, 120.0),), [(2000.0, 5000.0, 0.01)]), 1.0,
                        NO_COAST)


@pytest.mark.parametrize("vehicle", [TE, TE_REGEN], ids=["te", "te-regen"])
def test_dp_kernel_equals_twin(vehicle):
    track = fastrail.Track(stations_m=[0.0, 900.0],
                           speed_limits=[(0.0, 430.0, 60 * KMH), (430.0, 600.0, 40 * KMH), (600.0, 900.0, 70 * KMH)],
                           gradients=[(100.0, 470.0, 0.01), (470.0, 800.0, -0.015)], return_journey=False)
    sec, grid = track.sections[0], DPGrid(ds_m=60.0, da_m_s2=0.05)
    p_k, p_t = build_problem(vehicle, sec, grid), build_problem_reference(vehicle, sec, grid)
    for lam in (0.0, 1e5, 5e5):
        ck, fk, tk, nk = solve_compiled(p_k, lam)
        ct, ft, tt, nt = solve_reference(p_t, lam)
        assert math.isfinite(ck)
        assert ck == pytest.approx(ct, rel=1e-9, abs=1e-6) and fk == pytest.approx(ft, rel=1e-9, abs=1e-6)
        assert tk == pytest.approx(tt, rel=1e-9)
        np.testing.assert_array_equal(nk, nt)


# ---------------------------------------------------------------------------------------------
# every path


def test_time_optimal_optimise_hdf5_and_energy_flow(tmp_path):
    line = short_line()
    fast = fastrail.time_optimal(TE_REGEN, line, method="paper")
    best = fastrail.optimise(TE_REGEN, line, reserve=0.10, n_jobs=1, method="paper")
    assert best.energy_kwh < fast.energy_kwh and best.time_s == pytest.approx(
        sum(s.time_s for s in fast.sections) * 1.1 + 30.0, abs=0.05)
    best.to_hdf5(tmp_path / "te.h5")
    back = fastrail.read_hdf5(tmp_path / "te.h5")
    flow = back.energy_flow()  # the vehicle rebuilt from the stored JSON, its resistance law too
    assert all(abs(kwh) < 1e-6 for kwh, _ in flow.residuals().values())
    assert flow["regen_credit"] > 0.0


def test_sweep_and_compare(tmp_path):
    line = short_line()
    res = fastrail.sweep(TE, line, {"reserve": [0.05, 0.10], "vehicle.mass_kg": [80e3, 90e3]},
                         store=tmp_path / "s.h5", n_jobs=1, progress=False, settings=PAPER)
    table = fastrail.read_sweep(tmp_path / "s.h5")
    assert len(table) == 4 and np.all(table["energy_kwh"] > 0.0) and np.all(np.isnan(table["fuel_l"]))
    assert res is not None
    cmp = fastrail.compare(line, [TE, simple_vehicle()], n_jobs=1, method="paper")
    row = cmp.rows[0]
    assert row.kind == "tractive-effort" and row.energy_kwh > 0.0 and row.grid_kwh == pytest.approx(row.energy_kwh)


def test_optimal_reference_and_gap():
    line = short_line()
    fast = fastrail.time_optimal(TE, line, method="paper")
    best = fastrail.optimise(TE, line, n_jobs=1, method="paper")
    target = best.sections[0].time_s
    r = fastrail.optimal_reference(TE, line, 0, target, refine=False)
    assert r.fuel_kg == 0.0 and r.energy_j > 0.0 and r.time_s <= target + 0.1
    gap = (best.sections[0].energy_j - r.energy_j) / r.energy_j
    assert -0.03 < gap < 0.10
    assert fast.sections[0].time_s < target


def test_readers_run(tmp_path):
    examples = Path(__file__).parents[1] / "examples" / "formats"
    for name in ("railtoolkit_train.yaml", "osrd_rolling_stock.json"):
        if name.endswith(".yaml"):
            pytest.importorskip("yaml")
        veh = fastrail.load_vehicle(examples / name)
        assert isinstance(veh, fastrail.TractiveEffortVehicle)
        assert fastrail.time_optimal(veh, short_line(), method="paper").time_s > 0.0


def test_plot(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from fastrail import plot

    fast = fastrail.time_optimal(TE, short_line(), method="paper")
    plot.plot_speed(fast, out=tmp_path / "speed.png")
    plot.plot_journey(fast, out=tmp_path / "journey.png")
    assert (tmp_path / "speed.png").stat().st_size > 0 and (tmp_path / "journey.png").stat().st_size > 0


# ---------------------------------------------------------------------------------------------
# the cross-check of issue 16


def real_shaped_line(seed=642):
    """Ten stations over 41.5 km and back: 60 km/h throats at every station, 70-120 km/h pieces of
    0.6-2.5 km between them, gradients of -12 to +12 permille on pieces of 0.3-1.5 km."""
    rng = np.random.default_rng(seed)
    stations = np.concatenate([[0.0], np.cumsum([3200, 4700, 3500, 6400, 3200, 5500, 3600, 6700, 4700])])
    limits = []
    for a, b in zip(stations[:-1], stations[1:]):
        limits.append((a, a + 400.0, 60 * KMH))
        x = a + 400.0
        while x < b - 1000.0:
            x1 = min(x + float(rng.uniform(600.0, 2500.0)), b - 400.0)
            limits.append((x, x1, float(rng.choice([70, 80, 90, 100, 110, 120])) * KMH))
            x = x1
        limits.append((x, b, 60 * KMH))
    gradients, x = [], 0.0
    while x < stations[-1]:
        x1 = min(stations[-1], x + float(rng.uniform(300.0, 1500.0)))
        gradients.append((x, x1, float(rng.uniform(-0.012, 0.012))))
        x = x1
    return fastrail.Track(stations_m=list(stations), speed_limits=limits, gradients=gradients, dwell_s=30.0,
                          return_journey=True, name="real-shaped")


def test_fbs_db642_minimum_running_time_against_an_ode_and_the_vt642():
    vt642 = fastrail.load_vehicle("vt642")
    davis = Davis(vt642.rolling_coefficient * vt642.mass_kg * 9.80665, 0.0,
                  0.5 * vt642.air_density_kg_m3 * vt642.drag_coefficient * vt642.frontal_area_m2)
    te = fastrail.TractiveEffortVehicle(mass_kg=88e3, rot_factor=1.08, effort_curve=fbs_db642_curve(),
                                        brake_decel_m_s2=vt642.brake_decel_m_s2, resistance=davis,
                                        accel_max_m_s2=vt642.accel_max_m_s2, speed_max_m_s=120 * KMH,
                                        name="db642-fbs")
    line = real_shaped_line()
    assert len(line.sections) == 18
    assert sum(s.limit_x_m.size for s in line.sections) > 60 and sum(s.grade_x_m.size for s in line.sections) > 100
    oracle = sum(minimum_running_time_s(s, te.mass_kg, te.rot_factor, (te.effort_speeds_m_s, te.effort_forces_n),
                                        te.davis_coefficients, te.brake_decel_m_s2, te.accel_max_m_s2,
                                        te.speed_max_m_s) for s in line.sections)
    kernel = sum(s.time_s for s in fastrail.time_optimal(te, line, method="paper").sections)
    hydro = sum(s.time_s for s in fastrail.time_optimal(vt642, line, method="paper").sections)
    print(f"oracle {oracle:.1f} s, TE {kernel:.1f} s ({100 * (kernel / oracle - 1):+.2f} %), "
          f"VT642 {hydro:.1f} s ({100 * (hydro / oracle - 1):+.2f} %)")
    assert kernel == pytest.approx(oracle, rel=0.005)
    assert hydro == pytest.approx(oracle, rel=0.03)
