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

Into a limit drop the train coasts and then brakes where time is dear: the coasting curve ends on the
drop's braking curve at the coast-to-brake speed W (:func:`drop_brake_speed`), from where the train
brakes along the braking curve; at W at or below the limit it coasts all the way, as above. W is
Pontryagin's on level track with no regeneration (Howlett, Pudney; Albrecht et al. 2016): along a coast
the adjoint q of the speed keeps q R(v) / v - lambda / v constant, q = -V where the coast starts (a
hold at V, or the end of full power) and q = 0 where braking starts, so W = lambda V / (lambda + V R(V)),
lambda the time price. The family's price is that of a hold at p_va x the top speed, psi(v) = v^2 R'(v);
the eco searches take p_va up to 2 (``pack_braking.ECO_P_CEIL``) on a section with a drop, where above 1
the hold speed stays the top speed and only the price grows: on the 6 km line with an 80 km/h drop at a
5 % reserve the DP coasts from ~100 km/h and brakes from 88, the family from 87. V is the hold speed
before the drop (the train may meet the curve below it, still accelerating: W is then a little high,
and the search over p_va makes up for it). The curves depend on p_va: :func:`ensure_coast` rebuilds the
drops whose curve moved when p_va changes (not within an s_cr bisection).

A coasting curve is met only from below (``braking.curve_crossing(..., coasting=True)``): a train
above one cannot coast along it, and its first node, where a steep descent ends it, is no wall. The
eco family's other rule, rolling freely where holding the speed would need the brake, lives in the
step loop (``kernels.section``, ``floating``).

The eco section is a ``kernels.section_records.CurveSection`` with the coasting curves filled in,
with offsets of their own (``coast_offset``: every target's reaches the section start) and the point
where each ends (``coast_x_m``, ``coast_v_m_s``: the drop, or the point on its braking curve). The curve
method's section is the same record with ``method`` METHOD_CURVE and no coasting curves:
:func:`uses_coast` is a run-time flag of the one curve loop (and a compile-time False in the paper's). The curves depend on the body only
(mass, resistance), the braking curves' q and p_va: :func:`ensure_coast` rebuilds them in place when
those change.
"""

import math

import numpy as np
from numba.extending import overload

from ._jit import jit, jit_inline
from .braking import BUILD_OK, KEY_Q, LAW_STEP, LAW_V_TOP, NO_CURVE_W, curve_parts, integrate_curve, section_parts
from .section_records import METHOD_ECO, is_curve_type, uses_coast, uses_curves

# a descent's coasting curve ends where it falls below this speed [m/s] (as slow as a coasting train may run)
V_FLOOR_M_S = 1.0
# a descent's foot is a coasting target this share of v^2 below the limit: the chord between step ends
# departs from a curve by ~1e-5 of it where a gradient cuts a step, and the foot is a gradient piece start
FOOT_W_MARGIN = 1e-4
# RK4 steps of a coasting curve that moves with p_va span this many grid cells (braking.integrate_curve)
MOVED_STRIDE = 32
# coast_key layout: the body, the braking curves' q and the run's speeds the curves were built for
CK_MEFF, CK_MASS_G, CK_RC, CK_RL, CK_RQ, CK_Q, CK_V_PRICE, CK_V_HOLD = 0, 1, 2, 3, 4, 5, 6, 7
N_COAST_KEY = 8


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
    """(w, nodes, offsets, foot flags, end positions, end speeds) of a curve section's coasting curves (the curve method's: no
    curves, no feet); placeholders (never read) for the paper's section."""
    if uses_curves(sec):
        return sec.coast_w, sec.coast_nodes, sec.coast_offset, sec.coast_foot, sec.coast_x_m, sec.coast_v_m_s
    return (sec.v_start_m_s,) * 6


@overload(coast_parts, inline="always")
def _coast_parts_compiled(sec):
    if is_curve_type(sec) is True:
        return lambda sec: (sec.coast_w, sec.coast_nodes, sec.coast_offset, sec.coast_foot, sec.coast_x_m,
                            sec.coast_v_m_s)
    if is_curve_type(sec) is False:
        return lambda sec: (sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s,
                            sec.v_start_m_s)


@jit_inline
def drop_brake_speed(v_price, v_hold, rc, rl, rq):
    """The speed [m/s] at which a train that starts coasting at ``v_hold`` switches to the brake ahead
    of a limit drop, at the time price of the hold speed ``v_price`` (module docstring; 0: no brake)."""
    price = v_price * v_price * (rl + 2.0 * rq * v_price)  # psi(v) = v^2 R'(v) [W]
    if price <= 0.0 or v_hold <= 0.0:
        return 0.0
    return price * v_hold / (price + v_hold * (rc + rl * v_hold + rq * v_hold * v_hold))


@jit
def build_coast_curves(sec, meff, mass_g, rc, rl, rq, v_price, v_hold):
    """(Re)build every limit drop's coasting curve of an eco section in place for this body and the
    run's speeds (``v_price``: p_va x top speed, the time price; ``v_hold``: the hold speed): a drop
    whose coast-to-brake speed (:func:`drop_brake_speed`) lies above its limit gets the coasting curve
    into the point of its braking curve at that speed. The braking curves must be built (they are
    read); only the drops whose curve changes are integrated again."""
    lim_x, lim_v, grd_x, grd_g, tgt_x, tgt_v, v_init = section_parts(sec)
    cw, coff, cn, law = curve_parts(sec)
    ow, on, key, ooff, foot = sec.coast_w, sec.coast_nodes, sec.coast_key, sec.coast_offset, sec.coast_foot
    cx, cv = sec.coast_x_m, sec.coast_v_m_s
    same_body = (key[CK_MEFF] == meff and key[CK_MASS_G] == mass_g and key[CK_RC] == rc and key[CK_RL] == rl
                 and key[CK_RQ] == rq and key[CK_Q] == law[KEY_Q])
    inv_meff = 1.0 / meff
    h = law[LAW_STEP]
    n_tgt = tgt_x.shape[0]
    for j in range(n_tgt):
        if j == n_tgt - 1:
            on[j] = 0  # the stop: no coasting curve
            continue
        x0, v0 = tgt_x[j], tgt_v[j]
        v_top = law[LAW_V_TOP]
        stride = 1
        if foot[j] == 0.0:
            # the limit the train holds ahead of the drop: the piece that ends at it
            i = 0
            while i + 1 < lim_x.shape[0] and lim_x[i + 1] < tgt_x[j]:
                i += 1
            w_sw = drop_brake_speed(v_price, min(v_hold, lim_v[i]), rc, rl, rq)
            if w_sw > tgt_v[j]:
                # the first node of the drop's braking curve at or above that speed (a grid node: the
                # coasting curve then ends exactly on the braking curve)
                w_sw2 = w_sw * w_sw
                off_b = int(coff[j])
                for k in range(1, int(cn[j])):
                    wk = cw[off_b + k]
                    if wk >= NO_CURVE_W:
                        break
                    if wk >= w_sw2:
                        x0 = tgt_x[j] - k * h
                        v0 = math.sqrt(wk)
                        # a curve that moves with p_va is integrated only up to the highest limit before
                        # it (with the curves' margin), coarser (MOVED_STRIDE): rebuilt wherever p_va moves
                        # its end, the whole curve cell by cell doubled an eco journey's time on the
                        # built-in line. (Not the hold speed: a curve whose end stays is not rebuilt.)
                        v_lim = lim_v[0]
                        for i2 in range(1, lim_x.shape[0]):
                            if lim_x[i2] < x0:
                                v_lim = max(v_lim, lim_v[i2])
                        v_top = v_lim
                        stride = MOVED_STRIDE
                        break
        if same_body and on[j] > 0 and cx[j] == x0 and cv[j] == v0:
            continue
        cx[j] = x0
        cv[j] = v0
        off = int(ooff[j])
        cap = int(ooff[j + 1]) - off
        # a brake of zero force: resistance and gradient alone; a descent's foot: through the descent
        w_floor = V_FLOOR_M_S * V_FLOOR_M_S if foot[j] == 1.0 else -1.0
        n, _st, _x, _v, _g = integrate_curve(x0, v0, h, 0.0, 0.0, 0.0, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g,
                                            lim_x, lim_v, v_top, ow, off, cap, w_floor, stride)
        # st != BUILD_OK: coasting cannot slow the train there (a steep descent) -- the curve ends at its
        # last node (before it: NO_CURVE_W, never met) and the braking curve governs
        on[j] = n
    key[CK_MEFF] = meff
    key[CK_MASS_G] = mass_g
    key[CK_RC] = rc
    key[CK_RL] = rl
    key[CK_RQ] = rq
    key[CK_Q] = law[KEY_Q]
    key[CK_V_PRICE] = v_price
    key[CK_V_HOLD] = v_hold
    return BUILD_OK


def ensure_coast(sec, meff, mass_g, rc, rl, rq, v_price, v_hold):
    """The coasting curves for this body, braking curves and run, rebuilt only where the key differs
    (nothing to do for a section without coasting curves: the paper's, known at compile time, or the
    curve method's)."""
    if not uses_coast(sec):
        return BUILD_OK
    return _ensure_coast(sec, meff, mass_g, rc, rl, rq, v_price, v_hold)


@jit_inline
def _ensure_coast(sec, meff, mass_g, rc, rl, rq, v_price, v_hold):
    key = sec.coast_key
    if key[CK_MEFF] == meff and key[CK_MASS_G] == mass_g and key[CK_RC] == rc and key[CK_RL] == rl \
            and key[CK_RQ] == rq and key[CK_Q] == sec.curve_law[KEY_Q] and key[CK_V_PRICE] == v_price \
            and key[CK_V_HOLD] == v_hold:
        return BUILD_OK
    return build_coast_curves(sec, meff, mass_g, rc, rl, rq, v_price, v_hold)


@overload(ensure_coast, inline="always")
def _ensure_coast_compiled(sec, meff, mass_g, rc, rl, rq, v_price, v_hold):
    if is_curve_type(sec) is True:
        return lambda sec, meff, mass_g, rc, rl, rq, v_price, v_hold: _ensure_coast_if_eco(
            sec, meff, mass_g, rc, rl, rq, v_price, v_hold)
    if is_curve_type(sec) is False:
        return lambda sec, meff, mass_g, rc, rl, rq, v_price, v_hold: BUILD_OK


@jit_inline
def _ensure_coast_if_eco(sec, meff, mass_g, rc, rl, rq, v_price, v_hold):
    if sec.method[0] != METHOD_ECO:
        return BUILD_OK
    return _ensure_coast(sec, meff, mass_g, rc, rl, rq, v_price, v_hold)
