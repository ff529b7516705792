"""Library calls of a compiled kernel without Numba's per-call typing of the packed records.

Numba types every argument of every call. For the packed vehicle and section (nested named tuples of
~100 fields) that costs ~25-30 us, several times a short run's compiled work, so a Python loop of
``evaluate_section`` calls paid more for typing than for simulating (issue 15). The records are
cached objects (``pack_vehicle``, ``packed_section``): their Numba types are taken once per object
and the compiled overload is called through its entry point directly.

A pair of records is typed on its second call only (``numba.typeof`` of a record costs ~0.5 ms, more than
Numba's own dispatch): a loop over fresh vehicles never pays it. Whatever is not in the table -- an
unseen record, a signature not compiled yet, an argument of another type -- goes through the normal
dispatch, which compiles where needed, so results never depend on the path.
"""

import numba
import numpy as np
from numba import types
from numba.core.typing.typeof import Purpose

from .section import simulate

_HELD_MAX = 256
# (id(veh), id(sec)) -> [veh, sec, entry point or None]: the records are held, so that
# their ids are not reused while the entry stands (looking an overload up by its Numba types costs
# about as much as dispatching: the nested types hash slowly, so the entry point is kept too)
_held = {}
_SCALARS = (types.float64,) * 6 + (types.int64,)
_REC = types.Array(types.float64, 2, "C")


def _entry_point(veh, sec):
    key = (id(veh), id(sec))
    entry = _held.get(key)
    if entry is None or entry[0] is not veh or entry[1] is not sec:
        if len(_held) >= _HELD_MAX:
            _held.clear()
        _held[key] = [veh, sec, None]
        return None  # first call of this pair: typing it would cost more than dispatching
    if entry[2] is None:
        sig = (numba.typeof(veh, Purpose.argument), numba.typeof(sec, Purpose.argument)) + _SCALARS + (_REC,)
        compiled = simulate.overloads.get(sig)
        if compiled is None:
            return None  # not compiled yet: the normal dispatch below compiles it, the next call finds it
        entry[2] = compiled.entry_point
    return entry[2]


def simulate_call(veh, sec, length, p_va, s_cr, q, x, soc0, max_steps, rec):
    """``kernels.section.simulate`` with the same arguments and result, typed once per record pair.

    The scalars are converted on both paths, so the normal dispatch compiles the one signature the
    entry point is looked up by (an integer s_cr would otherwise compile another and leave the
    look-up failing, and typing again, on every call)."""
    args = (float(length), float(p_va), float(s_cr), float(q), float(x), float(soc0), int(max_steps))
    if isinstance(rec, np.ndarray) and rec.dtype == np.float64 and rec.ndim == 2 and rec.flags.c_contiguous:
        call = _entry_point(veh, sec)
        if call is not None:
            return call(veh, sec, *args, rec)
    return simulate(veh, sec, *args, rec)
