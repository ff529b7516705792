"""Braking curves from the real brake (issue 14): built once, looked up and crossed in the step loop.

The paper brakes at one constant deceleration b = q * brake_decel; its curves are parabolae. The
``"curve"`` braking method instead integrates, for every braking target (each limit drop and the
stop), the curve of the largest speed from which the train can still reach the target speed there,
backward on a distance grid of CURVE_STEP_M from the target:

    d(v^2)/d(-s) = 2 D(v, s),   D = (q F_b(v) + F_res(v, s) + F_grad(s)) / (k1 m),
    F_b(v) = min(a_cap k1 m, F_cap, P_cap / v)

(:func:`decel_m_s2`; the brake of ``kernels.pack_braking.brake_law``; a law with F_cap = P_cap = 0 is
the coasting curve, resistance and gradient only). The curve is stored as w = v^2 at the nodes x_j - k h and is linear in w between them, so a
phase of constant acceleration (also linear in w over s) meets it where a linear gap changes sign:
the crossing is exact within the grid cell (:func:`curve_crossing`), and time and fuel stay
continuous in the search parameters. Braking along a curve runs the chord to the curve point the
train reaches at the end of the step (:func:`curve_chord`): on the curve at every step end, within
~1e-5 of it in between.

Two solutions of the same ODE never cross, so the lowest curve ahead stays lowest until its target
(the same rule as the paper's largest chord deceleration).

The packed section of the method (and of the eco family) is a ``kernels.section_records.CurveSection``
(``kernels.pack_braking``): :func:`section_parts` / :func:`curve_parts` read any section record, and
``uses_curves`` is a compile-time constant of its class, so the paper's loop carries no curve code. The curves depend on q
and the vehicle's mass and resistance: :func:`ensure_curves` rebuilds them in place when these change (the
braking-force search of Hybrid 2), else does nothing.
"""

import math

import numpy as np
from numba.extending import overload

from ._jit import jit, jit_inline
from .section_records import is_curve_type, uses_curves

CURVE_STEP_M = 1.0  # grid of the curves [m]: cell error of the linear-in-v^2 representation < 1e-6 relative
NO_CURVE_W = 1e300  # v^2 "above every curve": before a curve's start (the train never runs that fast)
V_TOP_MARGIN = 1.05  # a curve ends above this times the line's highest speed
ON_CURVE_REL_TOL = 1e-4  # on the curve: v^2 - v_t^2 within this share of the curve's; the chord between
#                          step ends departs from the curve by ~1e-5 of it where a gradient cuts a step

# curve_law layout: the grid, the brake -- a deceleration cap [m/s^2] (times k1 m: a force that scales
# with the vehicle, as the paper's b), a force cap [N] and a power cap [W] -- and the key of the tables
LAW_STEP, LAW_V_TOP, LAW_DECEL_CAP, LAW_F_CAP, LAW_P_CAP = 0, 1, 2, 3, 4
KEY_Q, KEY_MEFF, KEY_MASS_G, KEY_RC, KEY_RL, KEY_RQ = 5, 6, 7, 8, 9, 10
# build status: 0 ok, 1 the brake cannot hold the line at a speed the train may run there
ERR_STATUS, ERR_TARGET, ERR_X, ERR_V, ERR_GRADE = 11, 12, 13, 14, 15
N_LAW = 16
BUILD_OK = 0
BUILD_BRAKE_WEAK = 1


def section_parts(sec):
    """The paper's 7 arrays of a packed section (either method)."""
    return sec[0], sec[1], sec[2], sec[3], sec[4], sec[5], sec[6]


@overload(section_parts, inline="always")
def _section_parts_compiled(sec):
    return lambda sec: (sec[0], sec[1], sec[2], sec[3], sec[4], sec[5], sec[6])


def curve_parts(sec):
    """(w, offsets, nodes, law) of a curve section; placeholders (never read) for the paper's."""
    if uses_curves(sec):
        return sec.curve_w, sec.curve_offset, sec.curve_nodes, sec.curve_law
    return sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s


@overload(curve_parts, inline="always")
def _curve_parts_compiled(sec):
    if is_curve_type(sec) is True:
        return lambda sec: (sec.curve_w, sec.curve_offset, sec.curve_nodes, sec.curve_law)
    if is_curve_type(sec) is False:
        return lambda sec: (sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s, sec.v_start_m_s)


@jit_inline
def decel_m_s2(v, f_cap, p_cap, q, f_grad, cos_g, rc, rl, rq, inv_meff):
    """Deceleration the law gives at speed ``v`` on a gradient of force ``f_grad`` (> 0 uphill)."""
    f_b = f_cap if v * f_cap <= p_cap else p_cap / v
    return (q * f_b + rc * cos_g + rl * v + rq * v * v + f_grad) * inv_meff


@jit_inline
def _limit_at(x, lim_x, lim_v):
    i = 0
    while i + 1 < lim_x.shape[0] and lim_x[i + 1] <= x:
        i += 1
    return lim_v[i]


@jit
def integrate_curve(x_end, v_end, h, f_cap, p_cap, q, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g, lim_x, lim_v,
                    v_top, w_out, off, cap, stride=1):
    """Integrate one curve backward from (x_end, v_end) into ``w_out[off:off + n]`` (v^2 at x_end - k h).

    RK4 in w = v^2 over each cell, split where a gradient piece starts. The curve ends one node past
    V_TOP_MARGIN * v_top or past the section start. Returns (n nodes, status, x, v, grade): status
    BUILD_BRAKE_WEAK where the brake cannot hold the train at any speed on a gradient the curve
    reaches at a speed the train may run there (at or below the limit), with the place; where it
    holds it only below the curve's speed, the curve falls backward toward that speed. With ``stride`` > 1 one RK4 step
    spans ``stride`` cells where no gradient piece starts inside them, the nodes between linear in v^2
    (a coasting curve rebuilt at every p_va, ``kernels.coasting``: its v^2 departs from a chord by ~1e-6
    of it over 32 m; a braking curve's, steeper, is built cell by cell).
    """
    w = v_end * v_end
    w_out[off] = w
    n = 1
    w_stop = (V_TOP_MARGIN * v_top) ** 2
    i_g = 0
    while i_g + 1 < grd_x.shape[0] and grd_x[i_g + 1] < x_end:
        i_g += 1
    p = x_end
    while n < cap:
        m = min(stride, cap - n)
        if m > 1 and i_g > 0 and grd_x[i_g] > x_end - (n + m - 1) * h:
            m = 1  # a gradient piece starts inside: cell by cell (the kink stays at its cell)
        p_cell = x_end - (n + m - 1) * h
        w_prev = w
        weak = False
        while p > p_cell:
            lo = max(p_cell, grd_x[i_g]) if i_g > 0 else p_cell
            g = grd_g[i_g]
            cos_g = 1.0 / math.sqrt(1.0 + g * g)
            f_grad = mass_g * g * cos_g
            span = p - lo
            k1 = 2.0 * decel_m_s2(math.sqrt(w), f_cap, p_cap, q, f_grad, cos_g, rc, rl, rq, inv_meff)
            if k1 <= 0.0 and (
                    w <= 0.0 or decel_m_s2(0.0, f_cap, p_cap, q, f_grad, cos_g, rc, rl, rq, inv_meff) <= 0.0):
                # the brake cannot hold the train here at any speed; where it holds it at a lower speed
                # (a power-capped electric brake grows as v falls) the curve is followed instead: v^2
                # falls backward toward that speed, and braking along it the train speeds up to the target
                weak = True
                break
            w2 = max(w + 0.5 * span * k1, 0.0)
            k2 = 2.0 * decel_m_s2(math.sqrt(w2), f_cap, p_cap, q, f_grad, cos_g, rc, rl, rq, inv_meff)
            w3 = max(w + 0.5 * span * k2, 0.0)
            k3 = 2.0 * decel_m_s2(math.sqrt(w3), f_cap, p_cap, q, f_grad, cos_g, rc, rl, rq, inv_meff)
            w4 = max(w + span * k3, 0.0)
            k4 = 2.0 * decel_m_s2(math.sqrt(w4), f_cap, p_cap, q, f_grad, cos_g, rc, rl, rq, inv_meff)
            w = w + span * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
            p = lo
            if i_g > 0 and p <= grd_x[i_g]:
                i_g -= 1
        if weak:
            v = math.sqrt(w)
            if v <= _limit_at(max(p, 0.0), lim_x, lim_v) + 1e-9:
                return n, BUILD_BRAKE_WEAK, p, v, grd_g[i_g]
            # faster than the limit here: the train is never on this part, the curve ends
            w_out[off + n] = NO_CURVE_W
            return n + 1, BUILD_OK, 0.0, 0.0, 0.0
        for i in range(1, m):
            w_out[off + n + i - 1] = w_prev + (w - w_prev) * (i / m)
        w_out[off + n + m - 1] = w
        n += m
        if w > w_stop or p_cell < 0.0:
            break
    return n, BUILD_OK, 0.0, 0.0, 0.0


@jit
def build_curves(sec, q, meff, mass_g, rc, rl, rq):
    """(Re)build every target's curve of a packed curve section in place for this q and vehicle body;
    the key in the law array records what they were built for. Returns the build status."""
    lim_x, lim_v, grd_x, grd_g, tgt_x, tgt_v, v_init = section_parts(sec)
    cw, coff, cn, law = curve_parts(sec)
    law[ERR_STATUS] = BUILD_OK
    inv_meff = 1.0 / meff
    f_cap = min(law[LAW_DECEL_CAP] * meff, law[LAW_F_CAP])
    n_tgt = tgt_x.shape[0]
    for j in range(n_tgt):
        off = int(coff[j])
        cap = int(coff[j + 1]) - off
        n, st, x, v, g = integrate_curve(tgt_x[j], tgt_v[j], law[LAW_STEP], f_cap, law[LAW_P_CAP], q, mass_g,
                                         rc, rl, rq, inv_meff, grd_x, grd_g, lim_x, lim_v, law[LAW_V_TOP], cw, off,
                                         cap)
        cn[j] = n
        if st != BUILD_OK:
            law[ERR_STATUS] = st
            law[ERR_TARGET] = j
            law[ERR_X] = x
            law[ERR_V] = v
            law[ERR_GRADE] = g
            break
    law[KEY_Q] = q
    law[KEY_MEFF] = meff
    law[KEY_MASS_G] = mass_g
    law[KEY_RC] = rc
    law[KEY_RL] = rl
    law[KEY_RQ] = rq
    return int(law[ERR_STATUS])


def ensure_curves(sec, q, meff, mass_g, rc, rl, rq):
    """The curves for this q and body, rebuilt only where the key differs. Returns the build status
    (BUILD_OK for the paper's section, which has none: in kernels a constant, so its loop does not
    compile the curve builder)."""
    if not uses_curves(sec):
        return BUILD_OK
    return _ensure_curves(sec, q, meff, mass_g, rc, rl, rq)


@overload(ensure_curves, inline="always")
def _ensure_curves_compiled(sec, q, meff, mass_g, rc, rl, rq):
    if is_curve_type(sec) is True:
        return lambda sec, q, meff, mass_g, rc, rl, rq: _ensure_curves(sec, q, meff, mass_g, rc, rl, rq)
    if is_curve_type(sec) is False:
        return lambda sec, q, meff, mass_g, rc, rl, rq: BUILD_OK


@jit_inline
def _ensure_curves(sec, q, meff, mass_g, rc, rl, rq):
    law = sec.curve_law
    if (law[KEY_Q] == q and law[KEY_MEFF] == meff and law[KEY_MASS_G] == mass_g and law[KEY_RC] == rc
            and law[KEY_RL] == rl and law[KEY_RQ] == rq):
        return int(law[ERR_STATUS])
    return build_curves(sec, q, meff, mass_g, rc, rl, rq)


@jit_inline
def curve_w(s, xj, cw, off, n, inv_h):
    """v^2 of the curve of the target at ``xj`` at position ``s`` (NO_CURVE_W before its start)."""
    kf = (xj - s) * inv_h
    if kf < 0.0:
        kf = 0.0
    k = int(kf)
    if k >= n - 1:
        return NO_CURVE_W
    w0 = cw[off + k]
    return w0 + (cw[off + k + 1] - w0) * (kf - k)


@jit_inline
def curve_crossing(s, v, a, tau_max, xj, vj, cw, off, n, h, inv_h, coasting=False):
    """Time at which a phase (s, v, a) meets the curve of target (xj, vj) before ``tau_max``, or inf.

    In v^2 over s the phase, v^2 + 2 a (x - s), and the curve are both linear in each cell: the
    first sign change of their gap, walked node by node over the phase's reach, is the exact
    crossing. Only crossings at or before the target count. A braking curve is met by a train
    above it at once, and at its first node; a coasting curve (``coasting``) only from below: a
    train above one cannot coast along it, and its first node is where coasting stops slowing the
    train (a steep descent), not a wall.
    """
    w_here = curve_w(s, xj, cw, off, n, inv_h)
    v2 = v * v
    g_prev = w_here - v2
    if g_prev <= 0.0:
        if coasting and v2 - w_here > (w_here - vj * vj) * ON_CURVE_REL_TOL:
            return np.inf
        return 0.0 if v > vj else np.inf
    if a < 0.0 and v + a * tau_max < 0.0:
        reach = -v2 / (2.0 * a)
    else:
        reach = v * tau_max + 0.5 * a * tau_max * tau_max
    x_end = min(s + reach, xj)
    x_first = xj - (n - 1) * h  # the curve's first node: none before it
    if x_end < x_first:
        return np.inf
    # the curve falls along s: a phase that never gets as fast as the curve's end of the reach misses it
    v2_max = max(v2, v2 + 2.0 * a * (x_end - s))
    if v2_max < curve_w(x_end, xj, cw, off, n, inv_h):
        return np.inf
    k = int((xj - s) * inv_h)
    x_prev = s
    if k >= n - 1:
        k = n - 1
        x_prev = x_first
        g_prev = cw[off + k] - (v2 + 2.0 * a * (x_prev - s))
        if g_prev <= 0.0:
            return np.inf if coasting else time_to_distance(v, a, x_prev - s)
        k -= 1
    while k >= 0:
        xn = xj - k * h
        last = False
        if xn >= x_end:
            xn = x_end
            last = True
            gn = curve_w(xn, xj, cw, off, n, inv_h) - (v2 + 2.0 * a * (xn - s))
        else:
            gn = cw[off + k] - (v2 + 2.0 * a * (xn - s))
        if xn > x_prev:
            if gn <= 0.0:
                xc = x_prev + (xn - x_prev) * g_prev / (g_prev - gn)
                return time_to_distance(v, a, xc - s)
            x_prev = xn
            g_prev = gn
        if last:
            break
        k -= 1
    return np.inf


@jit_inline
def time_to_distance(v, a, d):
    """Smallest tau >= 0 with v tau + a tau^2 / 2 = d, 0 for d <= 0, inf if never reached."""
    if d <= 0.0:
        return 0.0
    disc = v * v + 2.0 * a * d
    if disc < 0.0:
        return np.inf
    den = v + math.sqrt(disc)
    if den <= 0.0:
        return np.inf
    return 2.0 * d / den


@jit_inline
def curve_chord(s, v, tau, xj, vj, cw, off, n, h, inv_h):
    """Deceleration of the braking phase from (s, v) along the curve of target (xj, vj).

    The chord that ends, after ``tau``, on the curve: u = s_e - s with 2 u / tau - v = V(s_e), found
    cell by cell (the curve is linear in v^2 in each) and solved there in closed form. Where the
    target is reached within ``tau`` the chord to the target itself (as the paper's).
    """
    dx = xj - s
    if 2.0 * dx <= tau * (v + vj):
        return (v * v - vj * vj) / (2.0 * dx)
    k = int(dx * inv_h)
    if k > n - 1:
        k = n - 1
    x_prev = s
    w_prev = curve_w(s, xj, cw, off, n, inv_h)
    # no node before s + v tau / 2 ends the chord (2 (xn - s) / tau - v < 0 there): the walk starts two
    # nodes short of that point, in the state it would have reached them in (half the walk: ~6 % of a
    # restarted run on the curves, same result bit for bit)
    k_skip = int((dx - 0.5 * v * tau) * inv_h) + 2
    if k_skip < k:
        k = k_skip
        x_skip = xj - (k + 1) * h
        if x_skip > s:
            x_prev = x_skip
            w_prev = cw[off + k + 1]
    xn = xj
    wn = vj * vj
    while k >= 0:
        xn = xj - k * h
        wn = cw[off + k]
        if xn > x_prev:
            lhs = 2.0 * (xn - s) / tau - v
            if lhs >= 0.0 and lhs * lhs >= wn:
                break
            x_prev = xn
            w_prev = wn
        k -= 1
    # in the cell [x_prev, xn] the curve is w = wn + 2 dk (xn - x)
    dk = 0.0 if xn <= x_prev or w_prev >= NO_CURVE_W else (w_prev - wn) / (2.0 * (xn - x_prev))
    c = wn + 2.0 * dk * (xn - s)
    b_half = 0.5 * (v * tau - 0.5 * dk * tau * tau)
    disc = b_half * b_half - 0.25 * (v * v - c) * tau * tau
    u = b_half + math.sqrt(max(disc, 0.0))
    v_e = 2.0 * u / tau - v
    return (v - v_e) / tau
