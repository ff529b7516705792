"""Coasting curves into every limit drop and steep descent (issue 14, item 2): the ``method="eco"`` regime family.

For every lower limit ahead (not the stop) the curve of coasting -- resistance and gradient only, no
brake, no traction -- integrated backward from (x_drop, v_limit_after) with the braking-curve
builder of ``kernels.braking`` and a brake law of zero (F_b = 0). Where the coasting deceleration is
not positive (a descent at least as steep as the coasting equilibrium) coasting cannot bring the
speed down: the curve ends there (before it, "above every speed", never met) and the braking curve
governs. The stop has no coasting curve: it keeps the paper's structure (cruise to s_cr, coast,
brake along the real braking curve).

Ahead of a steep descent (one on which coasting at the limit still speeds the train up,
:func:`descent_feet`) the train coasts too: the curve of coasting backward from (the descent's foot,
its limit) runs through the descent (v falls backward, down to V_FLOOR_M_S) and rises before it (up to
where a climb starts: coasting up a climb to reach a descent costs more time than it saves), so a
train holding its speed meets it ahead of the descent, coasts into the descent below the hold speed
and reaches the foot at the limit without braking (the gravity it would have braked away drives it
instead; MARECO's coasting ahead of "accelerating slopes" is the same idea). The foot is a coasting
target among the section's braking targets (``coast_foot``), with a braking curve of one node (never
met). A descent too long to coast into (the curve falls to V_FLOOR_M_S within it) is entered at the
hold speed; the train then rolls on it, braking only at the limit.

A coasting curve is met only from below (``braking.curve_crossing(..., coasting=True)``): a train
above one cannot coast along it, and its first node, where a steep descent ends it, is no wall. The
eco family's other rule, rolling freely where holding the speed would need the brake, lives in the
step loop (``kernels.section``, ``floating``).

The eco section is a ``kernels.section_records.CurveSection`` with the coasting curves filled in,
with offsets of their own (``coast_offset``: every target's reaches the section start). The curve
method's section is the same record with ``method`` METHOD_CURVE and no coasting curves:
:func:`uses_coast` is a run-time flag of the one curve loop (and a compile-time False in the paper's). The curves depend on the body only
(mass, resistance): :func:`ensure_coast` rebuilds them in place when that changes.
"""

import math

import numpy as np
from numba.extending import overload

from ._jit import jit, jit_inline
from .braking import BUILD_OK, LAW_STEP, LAW_V_TOP, integrate_curve, section_parts
from .section_records import METHOD_ECO, is_curve_type, uses_coast, uses_curves

# a descent's coasting curve ends where it falls below this speed [m/s] (as slow as a coasting train may run)
V_FLOOR_M_S = 1.0
# a descent's foot is a coasting target this share of v^2 below the limit: the chord between step ends
# departs from a curve by ~1e-5 of it where a gradient cuts a step, and the foot is a gradient piece start
FOOT_W_MARGIN = 1e-4
# coast_key layout: the body the curves were built for
CK_MEFF, CK_MASS_G, CK_RC, CK_RL, CK_RQ = 0, 1, 2, 3, 4
N_COAST_KEY = 5


def descent_feet(sec, length_m, mass_g, rc, rl, rq, v_max):
    """(x [m], v [m/s]) of the foot of every steep descent of a packed section: the end of a run of
    gradient pieces on which coasting at the lowest limit over the piece (or ``v_max``) still speeds the
    train up (the downhill force above the running resistance there), with v the lowest such limit over
    the run, FOOT_W_MARGIN of v^2 below it. None at or within 1 m of the stop or of a braking target (a
    limit drop at the foot has its own curve). Plain Python, once per packed section."""
    lim_x, lim_v, grd_x, grd_g, tgt_x = sec[0], sec[1], sec[2], sec[3], sec[4]
    n_g = grd_x.shape[0]
    feet = []
    run_v = math.inf
    for i in range(n_g):
        x0 = float(grd_x[i])
        x1 = float(grd_x[i + 1]) if i + 1 < n_g else float(length_m)
        steep = False
        if x1 > x0:
            v_l = v_max
            for k in range(lim_x.shape[0]):
                if lim_x[k] < x1 and (k + 1 == lim_x.shape[0] or lim_x[k + 1] > x0):
                    v_l = min(v_l, float(lim_v[k]))
            g = float(grd_g[i])
            cos_g = 1.0 / math.sqrt(1.0 + g * g)
            steep = rc * cos_g + rl * v_l + rq * v_l * v_l + mass_g * g * cos_g < 0.0
            if steep:
                run_v = min(run_v, v_l)
        if math.isfinite(run_v) and (not steep or i + 1 == n_g):
            x_foot = x1 if steep else x0
            if x_foot < length_m - 1.0 and np.all(np.abs(tgt_x - x_foot) > 1.0):
                feet.append((x_foot, run_v * math.sqrt(1.0 - FOOT_W_MARGIN)))
            run_v = math.inf
    return feet


def coast_parts(sec):
    """(w, nodes, offsets, foot flags) of a curve section's coasting curves (the curve method's: no
    curves, no feet); placeholders (never read) for the paper's section."""
    if uses_curves(sec):
        return sec.coast_w, sec.coast_nodes, sec.coast_offset, sec.coast_foot
    return sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s


@overload(coast_parts, inline="always")
def _coast_parts_compiled(sec):
    if is_curve_type(sec) is True:
        return lambda sec: (sec.coast_w, sec.coast_nodes, sec.coast_offset, sec.coast_foot)
    if is_curve_type(sec) is False:
        return lambda sec: (sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s)


@jit
def build_coast_curves(sec, meff, mass_g, rc, rl, rq):
    """(Re)build every limit drop's coasting curve of an eco section in place for this body."""
    lim_x, lim_v, grd_x, grd_g, tgt_x, tgt_v, v_init = section_parts(sec)
    law = sec.curve_law
    ow, on, key, coff, foot = sec.coast_w, sec.coast_nodes, sec.coast_key, sec.coast_offset, sec.coast_foot
    inv_meff = 1.0 / meff
    n_tgt = tgt_x.shape[0]
    for j in range(n_tgt):
        if j == n_tgt - 1:
            on[j] = 0  # the stop: no coasting curve
            continue
        off = int(coff[j])
        cap = int(coff[j + 1]) - off
        # a brake of zero force: resistance and gradient alone; a descent's foot: through the descent
        w_floor = V_FLOOR_M_S * V_FLOOR_M_S if foot[j] == 1.0 else -1.0
        n, _st, _x, _v, _g = integrate_curve(tgt_x[j], tgt_v[j], law[LAW_STEP], 0.0, 0.0, 0.0, mass_g, rc, rl, rq,
                                            inv_meff, grd_x, grd_g, lim_x, lim_v, law[LAW_V_TOP], ow, off, cap,
                                            w_floor)
        # st != BUILD_OK: coasting cannot slow the train there (a steep descent) -- the curve ends at its
        # last node (before it: NO_CURVE_W, never met) and the braking curve governs
        on[j] = n
    key[CK_MEFF] = meff
    key[CK_MASS_G] = mass_g
    key[CK_RC] = rc
    key[CK_RL] = rl
    key[CK_RQ] = rq
    return BUILD_OK


def ensure_coast(sec, meff, mass_g, rc, rl, rq):
    """The coasting curves for this body, rebuilt only where the key differs (nothing to do for a
    section without coasting curves: the paper's, known at compile time, or the curve method's)."""
    if not uses_coast(sec):
        return BUILD_OK
    return _ensure_coast(sec, meff, mass_g, rc, rl, rq)


@jit_inline
def _ensure_coast(sec, meff, mass_g, rc, rl, rq):
    key = sec.coast_key
    if key[CK_MEFF] == meff and key[CK_MASS_G] == mass_g and key[CK_RC] == rc and key[CK_RL] == rl \
            and key[CK_RQ] == rq:
        return BUILD_OK
    return build_coast_curves(sec, meff, mass_g, rc, rl, rq)


@overload(ensure_coast, inline="always")
def _ensure_coast_compiled(sec, meff, mass_g, rc, rl, rq):
    if is_curve_type(sec) is True:
        return lambda sec, meff, mass_g, rc, rl, rq: _ensure_coast_if_eco(sec, meff, mass_g, rc, rl, rq)
    if is_curve_type(sec) is False:
        return lambda sec, meff, mass_g, rc, rl, rq: BUILD_OK


@jit_inline
def _ensure_coast_if_eco(sec, meff, mass_g, rc, rl, rq):
    if sec.method[0] != METHOD_ECO:
        return BUILD_OK
    return _ensure_coast(sec, meff, mass_g, rc, rl, rq)
