"""Library calls through the kernel entry points (kernels.entry): the same results as Numba's normal
dispatch, on every path (first call, typed calls, records it has not seen, a record of another
layout), for every built-in vehicle."""

import numpy as np
import pytest

import fastrail
from conftest import simple_vehicle
from fastrail.kernels import entry
from fastrail.kernels import layout as L
from fastrail.kernels.pack import max_steps_for, pack_vehicle
from fastrail.kernels.pack_braking import packed_section
from fastrail.kernels.section import NO_COAST, simulate

VEHICLES = ["vt642", "vt642-hybrid", "mireo-2", "mireo-plus-b"]


def _runs(vehicle, index, p_va, s_cr, x):
    track = fastrail.load_track("maintalbahn")
    sec = track.sections[index]
    vehicle = vehicle.on_line(track.max_limit_m_s)
    veh, psec, n = pack_vehicle(vehicle), packed_section(sec, vehicle, "paper", 1.0), max_steps_for(sec)
    soc0 = vehicle.battery.soc_start if vehicle.has_battery else 0.5
    args = (veh, psec, sec.length_m, p_va, s_cr, 1.0, x, soc0, n)
    ref = np.zeros((L.NREC, n))
    expected = simulate(*args, ref)
    out = []
    for _ in range(3):  # registered, typed, then through the entry point
        rec = np.zeros((L.NREC, n))
        out.append((entry.simulate_call(*args, rec), rec))
    return expected, ref, out, args


@pytest.mark.parametrize("name", VEHICLES)
def test_entry_calls_equal_dispatch(name):
    vehicle = fastrail.load_vehicle(name)
    x = 0.2 if vehicle.hybrid_active else 0.0
    for index, p_va, s_cr in ((3, 0.8, NO_COAST), (12, 0.6, 900.0)):
        expected, ref, out, args = _runs(vehicle, index, p_va, s_cr, x)
        for got, rec in out:
            assert got == expected
            np.testing.assert_array_equal(rec, ref)
    key = (id(args[0]), id(args[1]))
    assert entry._held[key][2] is not None  # the third call went through the entry point


def test_entry_falls_back_on_other_records():
    """A record of another layout and arguments of other types take Numba's own dispatch, unchanged."""
    vehicle = simple_vehicle()
    track = fastrail.load_track("maintalbahn")
    sec = track.sections[2]
    veh, psec, n = pack_vehicle(vehicle), packed_section(sec, vehicle, "paper", 1.0), max_steps_for(sec)
    ref = np.zeros((L.NREC, n))
    expected = simulate(veh, psec, sec.length_m, 0.9, NO_COAST, 1.0, 0.0, 0.5, n, ref)
    for _ in range(3):
        wide = np.zeros((L.NREC, 2 * n))[:, ::2]  # not C-contiguous
        assert entry.simulate_call(veh, psec, sec.length_m, 0.9, NO_COAST, 1.0, 0.0, 0.5, n, wide) == expected
        np.testing.assert_array_equal(wide, ref)
        # integer scalars where floats are expected are converted: the same result (no new compile)
        assert entry.simulate_call(veh, psec, sec.length_m, 0.9, NO_COAST, 1, 0, 0.5, n,
                                   np.zeros((L.NREC, n))) == expected

def test_entry_table_is_bounded():
    for _ in range(entry._HELD_MAX + 5):
        entry._entry_point(object(), object())
    assert len(entry._held) <= entry._HELD_MAX
