"""Coasting curves into every limit drop and steep descent (issue 14, item 2): the ``method="eco"`` regime family.

For every lower limit ahead (not the stop) the curve of coasting -- resistance and gradient only, no
brake, no traction -- integrated backward from (x_drop, v_limit_after) with the braking-curve
builder of ``kernels.braking`` and a brake law of zero (F_b = 0). Where the coasting deceleration is
not positive (a descent at least as steep as the coasting equilibrium) coasting cannot bring the
speed down: the curve ends there (before it, "above every speed", never met) and the braking curve
governs. The stop has no coasting curve: it keeps the paper's structure (cruise to s_cr, coast,
brake along the real braking curve).

Ahead of a steep descent (one on which coasting at the limit still speeds the train up,
:func:`descent_feet`) the train coasts too, from where Pontryagin's conditions put the coasting point
at the family's time price lambda (Khmelnitsky 2000; Howlett, Pudney, Vu 2009; MARECO's coasting ahead
of "accelerating slopes" is the same idea). Along a coast the adjoint eta of the speed obeys

    d(eta)/dx = (eta psi(v) - lambda) / (k1 m v^3),   psi(v) = v^2 R'(v),

eta = 1 where full power or a hold turns into the coast, and the coast ends either where it reaches
the limit on the descent, where the brake takes over (eta = 0: a brake that recovers nothing), or --
leaving the foot below the limit -- where it is back at the hold speed and the hold resumes (eta = 1).
The coasts through a descent are ordered by their (virtual) speed at the foot; the start of each of
SHOOT_TRIALS of them, found by integrating eta backward from its end, is a point of the descent's
*locus* (:func:`build_descent_locus`), stored as a curve of the section (v^2 on the curve grid, linear
between the points). It falls along s: a faster train coasts earlier. A train under power or holding its
speed that meets it from below rolls freely from there (``floating`` in ``kernels.section``) at least to
the foot, braking only at the limit, until it is back at the hold speed; where it meets no point of
the locus (at a low time price no coast of the family meets the conditions: the hold speed is left
behind before eta reaches 1) it enters the descent under power and rolls there. On the 8 km line with
a 2.5 % descent at a 5 % reserve the train coasts from 91 km/h 1.1 km before the descent, reaches the
limit 0.8 km down it and holds the limit after the foot (the DP reference: from 90 km/h ~1 km before,
the limit ~1 km down, the same hold). The foot is a target of the section (``coast_foot``) with a
braking curve of one node (never met); the locus is its "coasting curve", ending (``coast_x_m``,
``coast_v_m_s``) at the point nearest the descent, and met as a wall (a powered train above it coasts
at once), by powered running only. lambda is psi(p_va x the top speed): the eco searches take p_va up to
ECO_P_CEIL on a section with a descent, where above 1 only the price grows.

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
from .braking import (BUILD_OK, KEY_Q, LAW_STEP, LAW_V_TOP, NO_CURVE_W, curve_parts, decel_m_s2, integrate_curve,
                      section_parts)
from .section_records import METHOD_ECO, is_curve_type, uses_coast, uses_curves

# the slowest a coast ahead of a descent may run [m/s] (build_descent_locus)
V_FLOOR_M_S = 1.0
# a descent's foot is a coasting target this share of v^2 below the limit: the limit the coasts ahead of
# it reach on the descent (build_descent_locus), so that one met at the limit is never above it
FOOT_W_MARGIN = 1e-4
# RK4 steps of a coasting curve that moves with p_va span this many grid cells (braking.integrate_curve)
MOVED_STRIDE = 32
# coast_key layout: the body, the braking curves' q and the run's speeds the curves were built for
CK_MEFF, CK_MASS_G, CK_RC, CK_RL, CK_RQ, CK_Q, CK_V_PRICE, CK_V_HOLD = 0, 1, 2, 3, 4, 5, 6, 7
N_COAST_KEY = 8


# the locus of a descent's coasting points (:func:`build_descent_locus`): the shoot's step [m] (midpoint
# steps: eta's error ~(32 m / 1 km)^2), the trial coasts, the halvings that find the fastest one, and the
# highest virtual foot speed tried (times the limit at the foot)
SHOOT_DX_M = 32.0
SHOOT_TRIALS = 16
SHOOT_HALVINGS = 14
SHOOT_R_TOP = 4.0
# the scan for the band of coasts that start where the train may be powered, and its edges' halvings
SHOOT_SCAN = 64
SHOOT_EDGE_HALVINGS = 10


@jit_inline
def time_price_w(v, rl, rq):
    """psi(v) = v^2 R'(v) [W]: the time price of a hold at ``v`` (Pontryagin: eta = 1 on the hold)."""
    return v * v * (rl + 2.0 * rq * v)


@jit_inline
def _coast_accel(v, g, mass_g, rc, rl, rq, inv_meff):
    """Acceleration [m/s^2] of a coasting train at ``v`` on the gradient ``g``: the curves' law with no
    brake (resistance and gravity only)."""
    cos_g = 1.0 / math.sqrt(1.0 + g * g)
    return -decel_m_s2(v, 0.0, 0.0, 0.0, mass_g * g * cos_g, cos_g, rc, rl, rq, inv_meff)


@jit_inline
def _eta_rates(v, lam, rl, rq, inv_meff):
    """(alpha, beta) of the adjoint's d(eta)/dx = alpha eta - beta along a coast at ``v``."""
    inv = inv_meff / (v * v * v)
    return time_price_w(v, rl, rq) * inv, lam * inv


@jit_inline
def _step_behind(x, i, x_lo, grd_x, grd_g):
    """(piece, gradient, step, end) of a backward shoot step from ``x``: SHOOT_DX_M, cut where the
    gradient piece just behind ``x`` (grd_x[i] < x <= grd_x[i + 1], walked from ``i``) starts or at ``x_lo``."""
    while i > 0 and grd_x[i] >= x:
        i -= 1
    while i + 1 < grd_x.shape[0] and grd_x[i + 1] < x:
        i += 1
    h = SHOOT_DX_M
    x_new = x - h
    lo = max(grd_x[i], x_lo) if i > 0 else x_lo
    if x_new < lo:
        x_new = lo
        h = x - lo
    return i, grd_g[i], h, x_new


@jit_inline
def _step_ahead(x, i, grd_x, grd_g):
    """(piece, gradient, step, end) of a forward shoot step from ``x``: SHOOT_DX_M, cut where the next
    gradient piece starts (the piece holding ``x``: grd_x[i] <= x < grd_x[i + 1], walked from ``i``)."""
    while i + 1 < grd_x.shape[0] and grd_x[i + 1] <= x:
        i += 1
    while i > 0 and grd_x[i] > x:
        i -= 1
    h = SHOOT_DX_M
    x_new = x + h
    if i + 1 < grd_x.shape[0] and grd_x[i + 1] < x_new:
        x_new = grd_x[i + 1]
        h = x_new - x
    return i, grd_g[i], h, x_new


@jit
def _eta_after_foot(x_foot, r, v_post, x_end, lam, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g):
    """The adjoint eta at the foot of a coast that leaves it at ``r`` and rolls on until it is back at
    the hold speed ``v_post``, where eta = 1 (the hold resumes); NaN where it is not back before ``x_end``.
    eta is affine along the coast, eta(x) = A eta(foot) - B, so one forward pass gives eta(foot). Steps
    of SHOOT_DX_M, cut where a gradient piece starts."""
    x, w, a_m, b_m = x_foot, r * r, 1.0, 0.0
    i = 0
    while x < x_end:
        i, g, h, x_new = _step_ahead(x, i, grd_x, grd_g)
        w_mid = w + _coast_accel(math.sqrt(w), g, mass_g, rc, rl, rq, inv_meff) * h
        if w_mid <= V_FLOOR_M_S * V_FLOOR_M_S:
            return math.nan
        v_mid = math.sqrt(w_mid)
        w_new = w + 2.0 * _coast_accel(v_mid, g, mass_g, rc, rl, rq, inv_meff) * h
        al, be = _eta_rates(v_mid, lam, rl, rq, inv_meff)
        if w_new <= v_post * v_post:
            f = (w - v_post * v_post) / (w - w_new)  # the hold speed within the step
            a_m += al * a_m * f * h
            b_m += (al * b_m + be) * f * h
            return (1.0 + b_m) / a_m
        a_m += al * a_m * h
        b_m += (al * b_m + be) * h
        w = w_new
        x = x_new
    return math.nan


@jit
def _start_back(x, v, eta, lam, v_hold, x_lo, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g, lim_x, lim_v):
    """(x, v) where a coast that ends at (``x``, ``v``) with the adjoint ``eta`` starts: followed backward
    to where eta reaches 1 -- where full power or a hold turns into the coast (Khmelnitsky 2000; Howlett,
    Pudney, Vu 2009). NaN where it would start faster than the train may run there (the hold speed
    ``v_hold``) or on track where coasting speeds the train up, or where it runs above the limit, below
    V_FLOOR_M_S or before ``x_lo`` first. Steps of SHOOT_DX_M, cut where a gradient piece starts."""
    w = v * v
    if eta >= 1.0:
        return math.nan, math.nan
    i = 0
    k = 0
    while x > x_lo:
        i, g, h, x_new = _step_behind(x, i, x_lo, grd_x, grd_g)
        a0 = _coast_accel(v, g, mass_g, rc, rl, rq, inv_meff)
        w_mid = w - a0 * h
        if w_mid <= V_FLOOR_M_S * V_FLOOR_M_S:
            return math.nan, math.nan
        v_mid = math.sqrt(w_mid)
        w_new = w - 2.0 * _coast_accel(v_mid, g, mass_g, rc, rl, rq, inv_meff) * h
        if w_new <= V_FLOOR_M_S * V_FLOOR_M_S:
            return math.nan, math.nan
        al, be = _eta_rates(v_mid, lam, rl, rq, inv_meff)
        eta_new = eta - (al * eta - be) * h
        f = 1.0
        if eta_new >= 1.0:
            if a0 >= 0.0:
                # it would start where coasting speeds the train up (on the descent): there the eco
                # family rolls freely anyway, no point of the locus
                return math.nan, math.nan
            f = (1.0 - eta) / (eta_new - eta)
        x_a = x - f * h
        w_a = w + f * (w_new - w)
        while k < lim_x.shape[0] - 1 and lim_x[k + 1] <= x_a:
            k += 1
        while k > 0 and lim_x[k] > x_a:
            k -= 1
        # above the limit the coast is no train's; it starts at most at the hold speed (or the limit)
        if w_a > lim_v[k] * lim_v[k]:
            return math.nan, math.nan
        if eta_new >= 1.0 or (a0 < 0.0 and w_a > v_hold * v_hold):
            # (above the hold speed where coasting slows the train, it started faster still)
            if w_a > v_hold * v_hold:
                return math.nan, math.nan
            return x_a, math.sqrt(w_a)
        eta = eta_new
        w = w_new
        v = math.sqrt(w)
        x = x_new
    return math.nan, math.nan


@jit
def _limit_crossing(r, x_foot, v_t, x_lo, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g):
    """Where a coast whose unconstrained speed at the foot would be ``r`` (above the limit ``v_t``) passes
    the limit on the descent, followed backward; NaN where it is still above it off the descent."""
    x, w = x_foot, r * r
    wt = v_t * v_t
    i = 0
    while x > x_lo:
        i, g, h, x_new = _step_behind(x, i, x_lo, grd_x, grd_g)
        a0 = _coast_accel(math.sqrt(w), g, mass_g, rc, rl, rq, inv_meff)
        if a0 <= 0.0:
            return math.nan
        w_mid = w - a0 * h
        if w_mid <= wt:
            return x - (w - wt) / (2.0 * a0)  # within the first half step (a slow limit on a steep descent)
        w_new = w - 2.0 * _coast_accel(math.sqrt(w_mid), g, mass_g, rc, rl, rq, inv_meff) * h
        if w_new <= wt:
            return x - h * (w - wt) / (w - w_new)
        w = w_new
        x = x_new
    return math.nan


@jit
def _coast_start(r, x_foot, v_t, v_post, x_lo, x_hi, lam, v_hold, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g,
                 lim_x, lim_v):
    """(x, v) where the coast whose (virtual) speed at the foot is ``r`` starts. At or below the limit
    ``v_t`` it leaves the foot at r and is back at the hold speed with eta = 1; above it, it reaches the
    limit at c on the descent, where the brake takes over (eta = 0: holding the limit with a brake that
    recovers nothing)."""
    if r <= v_t:
        if r <= v_post:
            return math.nan, math.nan
        eta = _eta_after_foot(x_foot, r, v_post, x_hi, lam, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g)
        if math.isnan(eta):
            return math.nan, math.nan
        return _start_back(x_foot, r, eta, lam, v_hold, x_lo, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g, lim_x,
                           lim_v)
    c = _limit_crossing(r, x_foot, v_t, x_lo, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g)
    if math.isnan(c):
        return math.nan, math.nan
    return _start_back(c, v_t, 0.0, lam, v_hold, x_lo, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g, lim_x, lim_v)


@jit
def build_descent_locus(x_foot, v_t, v_price, v_hold, x_lo, x_hi, h, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g,
                        lim_x, lim_v, w_out, off, cap):
    """Fill ``w_out[off:off + n]`` with the locus of the coasting points ahead of the steep descent whose
    foot is (``x_foot``, limit ``v_t``), at the time price psi(``v_price``): v^2 at the nodes x_end - k h,
    linear between the points of SHOOT_TRIALS coasts (module docstring). A train under power or holding
    its speed that meets it from below starts to coast there. Returns (n nodes, x_end, v_end): the
    locus' point nearest the descent; n = 0 where no coast of the family meets the conditions."""
    lam = time_price_w(v_price, rl, rq)
    if lam <= 0.0 or v_hold <= 0.0:
        return 0, x_foot, v_t
    k = 0
    while k + 1 < lim_x.shape[0] and lim_x[k + 1] <= x_foot:
        k += 1
    v_post = min(v_hold, lim_v[k])
    r_lo = min(v_post, v_t) * (1.0 + 1e-9)
    # the fastest coast that still passes the limit on the descent
    lo, hi = v_t, SHOOT_R_TOP * v_t
    if not math.isnan(_limit_crossing(hi, x_foot, v_t, x_lo, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g)):
        lo = hi
    else:
        for _ in range(SHOOT_HALVINGS):
            mid = 0.5 * (lo + hi)
            if math.isnan(_limit_crossing(mid, x_foot, v_t, x_lo, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g)):
                hi = mid
            else:
                lo = mid
    r_hi = lo
    # the coasts that start where the train may be under power or holding lie in one band of r, often
    # narrow (a few % of it): scanned, its edges bisected, and the trials spread over it
    i0, i1 = -1, -1
    for n_r in range(SHOOT_SCAN):
        r = r_lo + (r_hi - r_lo) * n_r / (SHOOT_SCAN - 1)
        if not math.isnan(_coast_start(r, x_foot, v_t, v_post, x_lo, x_hi, lam, v_hold, mass_g, rc, rl, rq, inv_meff,
                                       grd_x, grd_g, lim_x, lim_v)[0]):
            if i0 < 0:
                i0 = n_r
            i1 = n_r
    if i0 < 0:
        return 0, x_foot, v_t
    r_a = r_lo + (r_hi - r_lo) * i0 / (SHOOT_SCAN - 1)
    r_b = r_lo + (r_hi - r_lo) * i1 / (SHOOT_SCAN - 1)
    for edge in range(2):
        if (edge == 0 and i0 == 0) or (edge == 1 and i1 == SHOOT_SCAN - 1):
            continue
        good = r_a if edge == 0 else r_b
        bad = r_lo + (r_hi - r_lo) * (i0 - 1 if edge == 0 else i1 + 1) / (SHOOT_SCAN - 1)
        for _ in range(SHOOT_EDGE_HALVINGS):
            mid = 0.5 * (good + bad)
            if math.isnan(_coast_start(mid, x_foot, v_t, v_post, x_lo, x_hi, lam, v_hold, mass_g, rc, rl, rq, inv_meff,
                                       grd_x, grd_g, lim_x, lim_v)[0]):
                bad = mid
            else:
                good = mid
        if edge == 0:
            r_a = good
        else:
            r_b = good
    px = np.empty(SHOOT_TRIALS)
    pw = np.empty(SHOOT_TRIALS)
    m = 0
    for n_r in range(SHOOT_TRIALS):
        # from the slowest coast to the fastest: their starts move back and up
        r = r_a + (r_b - r_a) * n_r / (SHOOT_TRIALS - 1)
        xa, va = _coast_start(r, x_foot, v_t, v_post, x_lo, x_hi, lam, v_hold, mass_g, rc, rl, rq, inv_meff, grd_x,
                              grd_g, lim_x, lim_v)
        # a locus that falls along s: each start before and above the one of the slower coast
        if not math.isnan(xa) and (m == 0 or (xa < px[m - 1] and va * va > pw[m - 1])):
            px[m] = xa
            pw[m] = va * va
            m += 1
    if m < 2:
        return 0, x_foot, v_t
    x_end = px[0]
    n = 0
    i = 0
    while n < cap:
        xn = x_end - n * h
        if xn < px[m - 1]:
            break
        while i + 2 < m and px[i + 1] > xn:
            i += 1
        w_out[off + n] = pw[i] + (pw[i + 1] - pw[i]) * (px[i] - xn) / (px[i] - px[i + 1])
        n += 1
    return n, x_end, math.sqrt(pw[0])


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
    price = time_price_w(v_price, rl, rq)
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
        if foot[j] == 1.0:
            # ahead of a steep descent: the locus of its coasting points at this price, rebuilt whenever
            # the price or the hold speed moves (the key)
            x_lo = tgt_x[j - 1] if j > 0 else 0.0
            off = int(ooff[j])
            n, cx[j], cv[j] = build_descent_locus(x0, v0, v_price, v_hold, x_lo, tgt_x[j + 1], h, mass_g, rc, rl, rq,
                                                  inv_meff, grd_x, grd_g, lim_x, lim_v, ow, off,
                                                  int(ooff[j + 1]) - off)
            on[j] = n
            continue
        if same_body and on[j] > 0 and cx[j] == x0 and cv[j] == v0:
            continue
        cx[j] = x0
        cv[j] = v0
        off = int(ooff[j])
        cap = int(ooff[j + 1]) - off
        # a brake of zero force: resistance and gradient alone
        n, _st, _x, _v, _g = integrate_curve(x0, v0, h, 0.0, 0.0, 0.0, mass_g, rc, rl, rq, inv_meff, grd_x, grd_g,
                                            lim_x, lim_v, v_top, ow, off, cap, stride)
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
