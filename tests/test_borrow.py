"""Borrowed records (kernels.borrow): the kernels count no references to the records' arrays, and read
and write the owners' data.

* Inside a compiled function a borrowed record holds the same values as the record, and a write through
  it lands in the caller's array (the braking and coasting curves are built in place that way).
* After runs and searches of every vehicle family and section kind, each array of the records has the
  Python reference count it had before: a reference dropped twice would free it under the caller, one
  kept would leak it.
"""

import sys

import numba
import numpy as np
import pytest

import fastrail
from conftest import simple_vehicle
from fastrail.kernels.borrow import borrowed
from fastrail.kernels.pack import max_steps_for, pack_limits, pack_vehicle
from fastrail.kernels.pack_braking import p_ceil_for, packed_section
from fastrail.kernels.search import optimise_section_paper
from fastrail.kernels.section import NO_COAST, run

MAINTAL = fastrail.load_track("maintalbahn")


def _arrays(record):
    if isinstance(record, np.ndarray):
        return [record]
    if isinstance(record, tuple):
        return [a for member in record for a in _arrays(member)]
    return []


@numba.njit
def _checksum(record):
    return np.sum(record[0]) + np.sum(record[1]) + np.sum(record[2])


@numba.njit
def _borrowed_checksum(record):
    return _checksum(borrowed(record))


@numba.njit
def _write_through(record, value):
    mine = borrowed(record)
    mine[0][1] = value
    return mine[1][0]


def test_a_borrowed_record_holds_the_records_values_and_writes_to_its_arrays():
    record = (np.arange(5.0), np.full(3, 2.5), np.ones((2, 3)))
    assert _borrowed_checksum(record) == _checksum(record) == 10.0 + 7.5 + 6.0
    assert _write_through(record, 42.0) == 2.5
    assert record[0][1] == 42.0  # the caller's array, not a copy


@pytest.mark.parametrize("name", ["vt642", "vt642-hybrid", "simple"])
@pytest.mark.parametrize("kind", ["paper", "curve", "eco"])
def test_runs_and_searches_leave_the_records_arrays_as_they_found_them(name, kind):
    vehicle = simple_vehicle() if name == "simple" else fastrail.load_vehicle(name)
    sec = MAINTAL.sections[5]  # a subsection with a limit drop: the eco record's coasting curves
    veh, psec = pack_vehicle(vehicle), packed_section(sec, vehicle, kind, 1.0)
    held = _arrays(veh) + _arrays(psec)
    counts = [sys.getrefcount(a) for a in held]
    steps = max_steps_for(sec)
    fast = run(veh, psec, sec.length_m, 1.0, NO_COAST, 1.0, 0.0, 0.5, steps)
    lim = pack_limits(fastrail.SearchSettings(), steps, p_ceil=p_ceil_for(psec))
    hybrid = name == "vt642-hybrid"
    soc0 = vehicle.battery.soc_start if hybrid else 0.5
    for _ in range(3):
        r = optimise_section_paper(veh, psec, sec.length_m, 1.0, 1.1 * fast.time_s, soc0, hybrid, lim, -1.0)
    assert r.status == 0
    assert [sys.getrefcount(a) for a in held] == counts
