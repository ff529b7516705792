"""The work the searches reuse (issue 15), held to the runs it replaces, bit for bit.

* Restarted runs (kernels.section.simulate_from, the cruise-end bisections' shared prefix): a run
  that goes on from the state another run saved gives the same totals as the run from departure,
  for every vehicle family and braking kind; a state from another run is never used.
* Timing records (kernels.families.timing_record): a hybrid's runs as the diesel's have its times,
  steps and trajectory, for both strategies, every x, q and cruise end.
"""

import numpy as np
import pytest

import fastrail
from conftest import simple_vehicle
from electric_cases import battery_electric, diesel_electric, electric_vehicle
from fastrail.kernels.families import timing_record
from fastrail.kernels.pack import max_steps_for, pack_vehicle
from fastrail.kernels.pack_braking import packed_section
from fastrail.kernels.layout import NREC, REC_A, REC_GEAR, REC_REGIME, REC_S, REC_T, REC_V
from fastrail.kernels.params import DieselParams
from fastrail.kernels.section import NO_COAST, ST_K, ST_S, ST_VALID, STATE_SIZE, run, run_from, simulate
from fastrail.track import KMH

MAINTAL = fastrail.load_track("maintalbahn")
# a line whose cruise end falls on a climb, a descent and before a limit drop and a rise
GRADED = fastrail.Track(
    stations_m=[0.0, 7000.0],
    speed_limits=[(0.0, 2500.0, 100 * KMH), (2500.0, 3500.0, 60 * KMH), (3500.0, 7000.0, 110 * KMH)],
    gradients=[(800.0, 2000.0, 0.015), (4000.0, 5500.0, -0.02)],
    return_journey=False,
)

# a 2.5 % descent: the eco family coasts ahead of it from its locus of coasting points and rolls to its foot
DESCENT = fastrail.Track(stations_m=[0.0, 8000.0], speed_limits=[(0.0, 8000.0, 100 * KMH)],
                         gradients=[(2000.0, 5000.0, -0.025)], return_journey=False)


def _vehicles():
    return {
        "vt642": fastrail.load_vehicle("vt642"),
        "vt642-hybrid": fastrail.load_vehicle("vt642-hybrid"),
        "mireo-2": fastrail.load_vehicle("mireo-2"),
        "mireo-plus-b": fastrail.load_vehicle("mireo-plus-b"),
        "simple": simple_vehicle(regen_fraction=0.6),
        "electric": electric_vehicle(),
        "battery-electric": battery_electric(),
        "diesel-electric": diesel_electric(),
    }


VEHICLES = _vehicles()


def _case(name, track, index, braking):
    vehicle = VEHICLES[name].on_line(track.max_limit_m_s)
    sec = track.sections[index]
    soc0 = vehicle.battery.soc_start if vehicle.has_battery else 0.5
    x = 0.3 if vehicle.hybrid_active else 0.0
    return (pack_vehicle(vehicle), packed_section(sec, vehicle, braking, 1.0), sec.length_m, soc0, x,
            max_steps_for(sec))


def _bisection_like(length, rng):
    """Cruise ends as a bisection visits them, plus the no-coast ends, in a random order of rising lows."""
    lows = np.sort(rng.uniform(0.0, length, 6))
    return [0.0, *lows, length, NO_COAST]


@pytest.mark.parametrize("name", sorted(VEHICLES))
@pytest.mark.parametrize("track,index,braking", [(MAINTAL, 3, "paper"), (MAINTAL, 12, "curve"),
                                                 (GRADED, 0, "paper"), (GRADED, 0, "curve"),
                                                 (GRADED, 0, "eco"), (DESCENT, 0, "eco")])
def test_restart_equals_a_run_from_departure(name, track, index, braking):
    veh, sec, length, soc0, x, n = _case(name, track, index, braking)
    rng = np.random.default_rng(7)
    for p_va in (0.55, 0.8, 1.0):
        ends = _bisection_like(length, rng)
        state = np.zeros((1, STATE_SIZE))
        saved = np.zeros((1, STATE_SIZE))
        steps_skipped = 0
        for lo in ends:
            # from the state of the last lower cruise end, for every end above it
            got = run_from(veh, sec, length, p_va, lo, 1.0, x, soc0, n, state, saved)
            assert got == run(veh, sec, length, p_va, lo, 1.0, x, soc0, n), (p_va, lo)
            for above in (lo + 0.37 * (length - lo), length):
                want = run(veh, sec, length, p_va, above, 1.0, x, soc0, n)
                assert run_from(veh, sec, length, p_va, above, 1.0, x, soc0, n, saved, np.zeros((1, 0))) == want
            assert saved[0, ST_VALID] == 1.0 and 0.0 <= saved[0, ST_S] <= length
            steps_skipped += int(saved[0, ST_K])
            state, saved = saved, state
        assert got.status == 0
        assert steps_skipped > 0  # the prefix is shared: the restarts skip steps


def test_a_state_of_another_run_is_not_used():
    """A saved state is used only by a run with the same inputs and a cruise end at or above its own:
    any other gives the run from departure."""
    veh, sec, length, soc0, x, n = _case("vt642", GRADED, 0, "paper")
    saved = np.zeros((1, STATE_SIZE))
    run_from(veh, sec, length, 0.8, 3000.0, 1.0, x, soc0, n, np.zeros((1, 0)), saved)
    assert saved[0, ST_K] > 0
    for p_va, s_cr, q, soc, steps in ((0.8, 2000.0, 1.0, soc0, n),  # a lower cruise end
                                       (0.7, 4000.0, 1.0, soc0, n), (0.8, 4000.0, 0.9, soc0, n),
                                       (0.8, 4000.0, 1.0, 0.6, n), (0.8, 4000.0, 1.0, soc0, n + 1)):
        want = run(veh, sec, length, p_va, s_cr, q, x, soc, steps)
        assert run_from(veh, sec, length, p_va, s_cr, q, x, soc, steps, saved.copy(), np.zeros((1, 0))) == want
    # a state that is not one (wrong size, not filled) is ignored too
    want = run(veh, sec, length, 0.8, 4000.0, 1.0, x, soc0, n)
    for bad in (saved[:, :-1].copy(), np.zeros((1, STATE_SIZE))):
        assert run_from(veh, sec, length, 0.8, 4000.0, 1.0, x, soc0, n, bad, np.zeros((1, 0))) == want


def test_the_state_is_the_first_step_the_cruise_end_decides():
    """The state of a run that coasts from s_cr lies within one step before the later of s_cr and the
    end of the departure acceleration (which runs to the desired speed whatever s_cr): the shared
    prefix is as long as it can be."""
    veh, sec, length, soc0, x, n = _case("vt642", MAINTAL, 3, "paper")
    step_m = VEHICLES["vt642"].speed_max_m_s  # the farthest one step goes
    states = {}
    for s_cr in (0.0, 0.3 * length, 0.6 * length, 0.9 * length):
        saved = np.zeros((1, STATE_SIZE))
        run_from(veh, sec, length, 0.8, s_cr, 1.0, x, soc0, n, np.zeros((1, 0)), saved)
        states[s_cr] = saved[0, ST_S]
    accelerated = states[0.0]
    assert 0.0 < accelerated < length
    for s_cr, s in states.items():
        assert max(s_cr, accelerated) - step_m < s <= max(s_cr, accelerated), (s_cr, s)


TRAJECTORY_ROWS = (REC_T, REC_S, REC_V, REC_A, REC_GEAR, REC_REGIME)


@pytest.mark.parametrize("strategy", ["constant", "ecms"])
@pytest.mark.parametrize("track,index,braking", [(MAINTAL, 3, "paper"), (MAINTAL, 20, "paper"),
                                                 (GRADED, 0, "paper"), (GRADED, 0, "curve")])
def test_a_hybrid_times_as_its_timing_record(strategy, track, index, braking):
    hybrid = VEHICLES["vt642-hybrid"]
    if hybrid.strategy != strategy:
        hybrid = hybrid.replace(strategy=strategy)
    vehicle = hybrid.on_line(track.max_limit_m_s)
    sec = track.sections[index]
    veh, psec, length, n = pack_vehicle(vehicle), packed_section(sec, vehicle, braking, 1.0), sec.length_m, \
        max_steps_for(sec)
    timing = timing_record(veh)
    assert isinstance(timing, DieselParams) and tuple(timing) == tuple(veh)
    soc0 = vehicle.battery.soc_start
    for p_va, s_cr, q, x in ((1.0, NO_COAST, 1.0, 0.0), (0.7, 0.4 * length, 1.0, 0.6), (0.85, 0.0, 0.6, -0.8),
                             (0.6, 0.7 * length, 0.8, 1.5), (0.9, length, 1.0, 1.0)):
        got = np.zeros((NREC, n))
        want = np.zeros((NREC, n))
        a = simulate(timing, psec, length, p_va, s_cr, q, 0.0, soc0, n, got)
        b = simulate(veh, psec, length, p_va, s_cr, q, x, soc0, n, want)
        assert (a.status, a.time_s, a.steps, a.s_end_m, a.traction_work_j, a.braking_work_j) == \
            (b.status, b.time_s, b.steps, b.s_end_m, b.traction_work_j, b.braking_work_j)
        for row in TRAJECTORY_ROWS:
            np.testing.assert_array_equal(got[row, :a.steps], want[row, :b.steps])
