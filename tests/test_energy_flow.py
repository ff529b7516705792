"""The energy-flow account (fastrail.energy): closure of every block on every vehicle kind, the totals
it must agree with, the journey as the sum of its parts, the HDF5 round trip, the figure and the CLI."""

import math

import pytest

import fastrail
from conftest import simple_vehicle
from electric_cases import diesel_electric
from fastrail.cli import main
from fastrail.energy import EnergyFlow, dwell_flow, section_flow, vehicle_from_json

J_PER_KWH = 3.6e6
EXACT = 1e-9

# a short line of two subsections, both ways, with a stop, climbs, a descent and a lower limit
LINE = fastrail.Track(
    stations_m=[0.0, 2500.0, 5000.0],
    speed_limits=[(0.0, 1200.0, 100 / 3.6), (1200.0, 1800.0, 60 / 3.6), (1800.0, 5000.0, 110 / 3.6)],
    gradients=[(300.0, 1500.0, 0.012), (1800.0, 2800.0, -0.015), (3200.0, 4500.0, 0.01)],
    dwell_s=[0.0, 30.0, 0.0], return_journey=True, name="energy-test")

KINDS = {
    "hydro-mechanic": lambda: fastrail.load_vehicle("vt642"),
    "hybrid": lambda: fastrail.load_vehicle("vt642-hybrid"),
    "simple": lambda: simple_vehicle(regen_fraction=0.5),
    "electric": lambda: fastrail.load_vehicle("mireo-2"),
    "battery-electric": lambda: fastrail.load_vehicle("mireo-plus-b"),
    "diesel-electric": diesel_electric,
}


@pytest.fixture(scope="module")
def runs():
    out = {}
    for kind, make in KINDS.items():
        vehicle = make()
        out[kind] = (vehicle, fastrail.optimise(vehicle, LINE, n_jobs=1, method="paper"))
    return out


def _block(flow, prefix):
    (name,) = [n for n in flow.residuals() if n.startswith(prefix)]
    return name


def _rel_residual(flow, prefix):
    name = _block(flow, prefix)
    (inputs,) = [total for n, total, _ in flow.blocks() if n == name]
    return flow.residuals()[name][0] / inputs


@pytest.mark.parametrize("kind", list(KINDS))
def test_wheel_balance_is_an_identity_of_the_record(runs, kind):
    vehicle, journey = runs[kind]
    for sec in journey.sections:
        flow = sec.energy_flow(vehicle)
        assert flow.vehicle_kind == kind
        assert abs(_rel_residual(flow, "wheel")) <= EXACT
        assert flow["kinetic_change"] == pytest.approx(0.0, abs=1e-9)  # stop to stop
        assert flow["traction_work"] * J_PER_KWH == pytest.approx(sec.traction_work_j, rel=1e-12)
        assert flow["braking_work"] * J_PER_KWH == pytest.approx(sec.braking_work_j, rel=1e-12)


@pytest.mark.parametrize("kind", ["simple", "electric", "battery-electric"])
def test_exact_kinds_close_every_block(runs, kind):
    vehicle, journey = runs[kind]
    flow = journey.energy_flow()
    for name, (resid, _) in flow.residuals().items():
        (inputs,) = [total for n, total, _ in flow.blocks() if n == name]
        assert abs(resid) <= EXACT * abs(inputs), name
    # the source of the account is the result's cost
    source = {"simple": "energy_net", "electric": "supply_net", "battery-electric": "battery_chemical"}[kind]
    assert flow[source] == pytest.approx(journey.energy_kwh, rel=1e-12)


def test_recuperated_is_the_results(runs):
    for kind in ("hybrid", "electric", "battery-electric"):
        vehicle, journey = runs[kind]
        for sec in journey.sections:
            flow = sec.energy_flow(vehicle)
            # (a hybrid step that holds traction and braking keeps one net M/G flow: stated on its own line)
            rec = flow["recuperated"] + flow["recuperated_with_traction"]
            assert rec * J_PER_KWH == pytest.approx(sec.recuperated_j, rel=1e-12, abs=1e-6)
            if kind == "hybrid":
                assert abs(flow["recuperated_with_traction"]) <= 0.01 * flow["recuperated"]
        flow = journey.energy_flow()
        rec = flow["recuperated"] + flow["recuperated_with_traction"]
        assert rec == pytest.approx(journey.recuperated_kwh, rel=1e-12)
        assert journey.recuperated_kwh > 0.0, kind


@pytest.mark.parametrize("kind", ["hydro-mechanic", "hybrid", "diesel-electric"])
def test_fuel_is_fuel_mass_times_lhv(runs, kind):
    vehicle, journey = runs[kind]
    lhv = vehicle.engine.fuel_lhv_j_kg
    flow = journey.energy_flow()
    assert flow["fuel"] * J_PER_KWH == pytest.approx(journey.fuel_kg * lhv, rel=1e-12)
    assert flow["fuel_standing"] * J_PER_KWH == pytest.approx(journey.dwell_fuel_kg * lhv, rel=1e-12)
    for sec in journey.sections:
        assert sec.energy_flow(vehicle)["fuel"] * J_PER_KWH == pytest.approx(sec.fuel_kg * lhv, rel=1e-12)
    # the engine block is closed by the engine's own equations (fuel map, eq. (1)); the diesel-electric's
    # fuel comes from the generator set's table (interpolated in power): a small residual, stated
    tol = 2e-3 if kind == "diesel-electric" else EXACT
    assert abs(_rel_residual(flow, "engine")) <= tol


BALANCE = 1e-3  # issue 13: chemical energy x efficiencies = wheel work + losses within 0.1 % per journey


@pytest.mark.parametrize("kind", list(KINDS))
def test_every_block_balances_within_a_tenth_of_a_percent(runs, kind):
    """The engine's and the M/G's operating point at each phase's mean speed (kernels.section): the
    drive shaft does the wheel work F ds through the efficiencies, so no block of the account -- the
    transmission and the hybrid's braking path included -- leaves more than 0.1 % of its inputs."""
    vehicle, journey = runs[kind]
    flow = journey.energy_flow()
    for name, (resid, _) in flow.residuals().items():
        (inputs,) = [total for n, total, _ in flow.blocks() if n == name]
        assert abs(resid) <= BALANCE * abs(inputs), (name, resid, inputs)


def _te_vehicle():
    from fastrail.vehicles.resistance import Davis
    curve = [(0.0, 120e3), (5.0, 118e3), (12.0, 100e3), (20.0, 60e3), (30.0, 40e3), (44.0, 27e3)]
    return fastrail.TractiveEffortVehicle(mass_kg=90e3, rot_factor=1.07, effort_curve=curve, brake_decel_m_s2=0.8,
                                          resistance=Davis(1600.0, 25.0, 5.5), efficiency=0.82,
                                          regen_fraction=0.3, speed_max_m_s=44.0)


# (the hybrid's time-optimal run, M/G off, is its diesel's: covered by "diesel time-optimal"; its
# journey's energy_flow() does not yet join the diesel sections with the hybrid's standing -- issue 13 item 4)
@pytest.mark.parametrize("case", ["diesel time-optimal", "hybrid-2 (braking optimised)",
                                  "tractive-effort", "electric time-optimal"])
def test_the_other_runs_balance_within_a_tenth_of_a_percent(case):
    """The balance on the runs the fuel-optimised fixture leaves out: time-optimal runs (full load,
    where the step-start force and the mean-speed engine point differ most), the hybrid with its braking
    force optimised (Hybrid 2) and the tractive-effort vehicle."""
    if case == "diesel time-optimal":
        vehicle = fastrail.load_vehicle("vt642")
        journey = fastrail.time_optimal(vehicle, LINE, method="paper")
    elif case == "hybrid-2 (braking optimised)":
        vehicle = fastrail.load_vehicle("vt642-hybrid")
        journey = fastrail.optimise(vehicle, LINE, n_jobs=1, optimise_braking=True, method="paper")
    elif case == "tractive-effort":
        vehicle = _te_vehicle()
        journey = fastrail.optimise(vehicle, LINE, n_jobs=1, method="paper")
    else:
        vehicle = fastrail.load_vehicle("mireo-2")
        journey = fastrail.time_optimal(vehicle, LINE, method="paper")
    flow = journey.energy_flow()
    for name, (resid, _) in flow.residuals().items():
        (inputs,) = [total for n, total, _ in flow.blocks() if n == name]
        assert abs(resid) <= BALANCE * abs(inputs), (name, resid, inputs)


@pytest.mark.parametrize("x", [-0.5, 0.0, 0.9])
def test_a_hybrid_step_with_traction_and_recuperation_balances(x):
    """A step that holds the end of a cruise and the start of a braking (here into the 60 km/h limit at
    1200 m, braking factor 0.55) keeps one net M/G energy; where it generates, its energy comes from the
    wheels' braking work. The account books it so (the drive shaft was left -1.4 % short before): exact
    at x = 0, and with the traction phase's share of the net flow in the residual otherwise."""
    vehicle = fastrail.load_vehicle("vt642-hybrid")
    target = 1.1 * fastrail.time_optimal(vehicle, LINE, method="paper").sections[0].time_s
    sec = fastrail.evaluate_section(vehicle, LINE, 0, 0.55, target_time_s=target, x=x, q=0.5542, method="paper")
    tr = sec.trajectory
    both = (tr.traction_force_n > 0.0) & (tr.braking_force_n > 0.0) & (tr.mg_power_w < 0.0)
    assert both.any()  # the case is there
    flow = sec.energy_flow(vehicle)
    assert flow.quantities["wheel_to_mg_in_traction"] > 0.0
    for name, (resid, _) in flow.residuals().items():
        (inputs,) = [total for n, total, _ in flow.blocks() if n == name]
        assert abs(resid) <= BALANCE * abs(inputs), (name, resid, inputs)


def test_hybrid_electric_path_and_braking(runs):
    vehicle, journey = runs["hybrid"]
    flow = journey.energy_flow()
    assert abs(_rel_residual(flow, "electric path")) <= EXACT
    # battery: chemical = terminal + R I^2, the SOC balanced per subsection
    assert abs(flow["battery_chemical"]) < 0.02 * flow["recuperated"]
    # the M/G's braking share at the mean speed: its power x tau is its share of F ds, the block closes
    assert abs(_rel_residual(flow, "braking")) <= EXACT
    assert flow["friction_brake"] > 0.0
    assert flow["aux_electric"] == pytest.approx(
        vehicle.n_units * vehicle.aux_electric_share * vehicle.engine.aux_const_w * journey.time_s / J_PER_KWH,
        rel=1e-9)


def test_diesel_electric_generator_block_is_exact(runs):
    flow = runs["diesel-electric"][1].energy_flow()
    assert abs(_rel_residual(flow, "generators")) <= EXACT
    assert flow["friction_brake"] == pytest.approx(flow["braking_work"], rel=1e-15)


@pytest.mark.parametrize("kind", list(KINDS))
def test_journey_is_the_sum_of_its_sections_and_dwell(runs, kind):
    vehicle, journey = runs[kind]
    total = journey.energy_flow(vehicle)
    parts = dwell_flow(journey, vehicle)
    for sec in journey.sections:
        parts = parts + section_flow(sec, vehicle)
    keys = set(total.quantities) | set(parts.quantities)
    for key in keys:
        assert total[key] == pytest.approx(parts[key], rel=1e-12, abs=1e-12), key
    if kind in ("hydro-mechanic", "hybrid"):
        # standing: the result's idle fuel against the engine model
        stand = dwell_flow(journey, vehicle)
        assert abs(_rel_residual(stand, "engine")) <= 1e-9


def test_hdf5_round_trip_and_vehicle_from_json(runs, tmp_path):
    for kind in ("hybrid", "battery-electric"):
        vehicle, journey = runs[kind]
        assert vehicle_from_json(journey.vehicle_json) == vehicle
        path = tmp_path / f"{kind}.h5"
        journey.to_hdf5(path)
        back = fastrail.read_hdf5(path).energy_flow()
        for key, value in journey.energy_flow().quantities.items():
            assert back.quantities[key] == pytest.approx(value, rel=1e-12, abs=1e-9), key


def test_table_and_dict(runs):
    vehicle, journey = runs["hybrid"]
    flow = journey.energy_flow()
    text = str(flow)
    assert text == flow.format()
    assert text.count("residual = inputs - (outputs + losses)") == len(flow.blocks())
    d = flow.to_dict()
    assert d["vehicle_kind"] == "hybrid" and len(d["blocks"]) == 5
    for block in d["blocks"]:
        lines = block["lines"]
        ins = sum(ln["kwh"] for ln in lines if ln["role"] == "in")
        rest = sum(ln["kwh"] for ln in lines if ln["role"] in ("out", "loss"))
        assert block["residual_kwh"] == pytest.approx(ins - rest, abs=1e-9)
        assert math.isfinite(block["residual_percent"])
    with pytest.raises(fastrail.FastrailError, match="cannot add"):
        flow + runs["simple"][1].energy_flow()
    assert isinstance(flow + flow, EnergyFlow)


def test_plot_energy_flow_returns_a_figure(runs, tmp_path):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    import fastrail.plot

    flow = runs["hybrid"][1].energy_flow()
    fig = fastrail.plot.plot_energy_flow(flow, out=tmp_path / "flow.png")
    assert isinstance(fig, Figure)
    assert (tmp_path / "flow.png").stat().st_size > 0


def test_cli_optimise_energy_prints_the_table(tmp_path, capsys):
    track = tmp_path / "line.toml"
    track.write_text(
        'kind = "track"\nname = "short"\n[line]\nstations_m = [0.0, 3000.0]\nreturn_journey = false\n'
        '[speed_limits]\nforth_kmh = [[0.0, 3000.0, 100.0]]\n')
    assert main(["optimise", "--track", str(track), "--jobs", "1", "--energy"]) == 0
    text = capsys.readouterr().out
    assert "Energy flow: vt642, fuel-optimised, short" in text
    assert "residual = inputs - (outputs + losses)" in text and "friction brake" in text
