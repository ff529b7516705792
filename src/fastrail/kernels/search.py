"""Compiled searches of one subsection: s_cr by bisection, p_va by golden section (paper eq. 7).

They never raise: each returns a status code of ``fastrail.kernels.codes`` that the Python layer turns
into a message. Keeping the nested searches in compiled code avoids ~10^3 Python calls per
subsection.
"""

import math

from ._jit import jit
from .codes import (
    OK,
    SEARCH_EARLY,
    SEARCH_INFEASIBLE,
    SEARCH_OK,
    SEARCH_SIM_FAILED,
    SEARCH_SOC_HIGH,
    SEARCH_SOC_JUMP,
    SEARCH_SOC_LOW,
)
from .section import run

INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0


@jit
def solve_cruise_end(veh, sec, length, p_va, q, target_t, max_steps, t_tol, x_tol, max_iter, x=0.0, soc0=0.5):
    """Cruise end s_cr [m] such that the running time equals ``target_t`` (bisection).

    Time falls as s_cr grows (coasting later). Returns (status, s_cr, time, fuel, simulations).
    SEARCH_INFEASIBLE: even without coasting the run is slower than the target;
    SEARCH_EARLY: even coasting from the end of the acceleration it arrives before the target.
    """
    st, t_fast, f_fast = run(veh, sec, length, p_va, length, q, x, soc0, max_steps)[:3]
    if st != OK:
        return SEARCH_SIM_FAILED, length, t_fast, f_fast, 1
    if t_fast > target_t + t_tol:
        return SEARCH_INFEASIBLE, length, t_fast, f_fast, 1
    if t_fast >= target_t - t_tol:
        return SEARCH_OK, length, t_fast, f_fast, 1
    st, t_slow, f_slow = run(veh, sec, length, p_va, 0.0, q, x, soc0, max_steps)[:3]
    if st != OK:
        return SEARCH_SIM_FAILED, 0.0, t_slow, f_slow, 2
    if t_slow < target_t - t_tol:
        return SEARCH_EARLY, 0.0, t_slow, f_slow, 2
    lo = 0.0  # slow side: time >= target
    hi = length  # fast side: time <= target
    best_x, best_t, best_f = 0.0, t_slow, f_slow
    n = 2
    for _ in range(max_iter):
        mid = 0.5 * (lo + hi)
        st, t_mid, f_mid = run(veh, sec, length, p_va, mid, q, x, soc0, max_steps)[:3]
        n += 1
        if st != OK:
            return SEARCH_SIM_FAILED, mid, t_mid, f_mid, n
        if abs(t_mid - target_t) < abs(best_t - target_t):
            best_x, best_t, best_f = mid, t_mid, f_mid
        if abs(t_mid - target_t) <= t_tol:
            break
        if t_mid > target_t:
            lo = mid
        else:
            hi = mid
        if hi - lo <= x_tol:
            break
    return SEARCH_OK, best_x, best_t, best_f, n


@jit
def _no_coast_time(veh, sec, length, p_va, q, max_steps):
    st, t = run(veh, sec, length, p_va, length, q, 0.0, 0.5, max_steps)[:2]
    return st, t


@jit
def _coast_at_once_time(veh, sec, length, p_va, q, max_steps):
    st, t = run(veh, sec, length, p_va, 0.0, q, 0.0, 0.5, max_steps)[:2]
    return st, t


@jit
def _bisect_p(veh, sec, length, q, target_t, max_steps, lo, hi, coast, p_tol, max_iter):
    """p_va in [lo, hi] where the (no-coast or coast-at-once) time crosses ``target_t``.

    Time falls as p_va grows; ``lo`` is slow (time >= target), ``hi`` fast.
    Returns (status, p, simulations).
    """
    n = 0
    for _ in range(max_iter):
        if hi - lo <= p_tol:
            break
        mid = 0.5 * (lo + hi)
        if coast:
            st, t = _coast_at_once_time(veh, sec, length, mid, q, max_steps)
        else:
            st, t = _no_coast_time(veh, sec, length, mid, q, max_steps)
        n += 1
        if st != OK:
            return SEARCH_SIM_FAILED, mid, n
        if t > target_t:
            lo = mid
        else:
            hi = mid
    return SEARCH_OK, (hi if not coast else lo), n


@jit
def feasible_p_range(veh, sec, length, q, target_t, max_steps, p_floor, p_ceil, p_tol, max_iter):
    """[p_min, p_max]: the desired-speed fractions for which s_cr can meet ``target_t``.

    p_min: slowest v_d that still makes the time without coasting; p_max: fastest v_d for which
    coasting right after the acceleration is not already too early.
    Returns (status, p_min, p_max, simulations).
    """
    st, t_ceil = _no_coast_time(veh, sec, length, p_ceil, q, max_steps)
    if st != OK:
        return SEARCH_SIM_FAILED, p_ceil, p_ceil, 1
    if t_ceil > target_t:
        return SEARCH_INFEASIBLE, p_ceil, p_ceil, 1
    n = 1
    st, t_floor = _no_coast_time(veh, sec, length, p_floor, q, max_steps)
    n += 1
    if st != OK:
        return SEARCH_SIM_FAILED, p_floor, p_floor, n
    if t_floor <= target_t:
        p_min = p_floor
    else:
        st, p_min, k = _bisect_p(veh, sec, length, q, target_t, max_steps, p_floor, p_ceil, False,
                                 p_tol, max_iter)
        n += k
        if st != OK:
            return st, p_min, p_min, n
    st, t_c = _coast_at_once_time(veh, sec, length, p_ceil, q, max_steps)
    n += 1
    if st != OK:
        return SEARCH_SIM_FAILED, p_min, p_ceil, n
    if t_c >= target_t:
        p_max = p_ceil
    else:
        st, p_max, k = _bisect_p(veh, sec, length, q, target_t, max_steps, p_min, p_ceil, True,
                                 p_tol, max_iter)
        n += k
        if st != OK:
            return st, p_min, p_max, n
        if p_max < p_min:
            p_max = p_min
    return SEARCH_OK, p_min, p_max, n


@jit
def balance_soc(veh, sec, length, p_va, s_cr, q, soc0, max_steps, soc_tol, x_tol, max_iter):
    """Boosting factor x in [-1, 1] with SOC(end) = SOC(start): the paper's balance per subsection.

    SOC(end) falls monotonically as x grows. A bracketed root search on [-1, 1]: false position
    with the Illinois correction, which keeps the bisection's guarantee (the bracket always holds
    the root) but needs ~6 simulations instead of ~20, because SOC(end) is close to linear in x.
    Returns (status, x, time, fuel, soc_end, recuperated, simulations).
    """
    r = run(veh, sec, length, p_va, s_cr, q, -1.0, soc0, max_steps)
    if r[0] != OK:
        return SEARCH_SIM_FAILED, -1.0, r[1], r[2], r[7], r[8], 1
    if r[7] < soc0 - soc_tol:
        return SEARCH_SOC_LOW, -1.0, r[1], r[2], r[7], r[8], 1
    if r[7] <= soc0 + soc_tol:
        return SEARCH_OK, -1.0, r[1], r[2], r[7], r[8], 1
    lo, f_lo = -1.0, r[7] - soc0  # f > 0: SOC ends too high, x too small
    r = run(veh, sec, length, p_va, s_cr, q, 1.0, soc0, max_steps)
    if r[0] != OK:
        return SEARCH_SIM_FAILED, 1.0, r[1], r[2], r[7], r[8], 2
    if r[7] > soc0 + soc_tol:
        return SEARCH_SOC_HIGH, 1.0, r[1], r[2], r[7], r[8], 2
    if r[7] >= soc0 - soc_tol:
        return SEARCH_OK, 1.0, r[1], r[2], r[7], r[8], 2
    hi, f_hi = 1.0, r[7] - soc0
    n = 2
    side = 0
    x = 0.0
    for _ in range(max_iter):
        x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not (lo < x < hi):
            x = 0.5 * (lo + hi)
        r = run(veh, sec, length, p_va, s_cr, q, x, soc0, max_steps)
        n += 1
        if r[0] != OK:
            return SEARCH_SIM_FAILED, x, r[1], r[2], r[7], r[8], n
        f = r[7] - soc0
        if abs(f) <= soc_tol or hi - lo <= x_tol:
            break
        if f > 0.0:
            lo, f_lo = x, f
            if side == -1:
                f_hi *= 0.5  # Illinois: the stale end's value is halved
            side = -1
        else:
            hi, f_hi = x, f
            if side == 1:
                f_lo *= 0.5
            side = 1
    if abs(r[7] - soc0) > soc_tol:
        # the bracket closed on a jump of SOC(end) (or the iterations ran out): not balanced
        return SEARCH_SOC_JUMP, x, r[1], r[2], r[7], r[8], n
    return SEARCH_OK, x, r[1], r[2], r[7], r[8], n


@jit
def fuel_at(veh, sec, length, p_va, q, target_t, soc0, balance, max_steps, t_tol, x_tol, max_iter, soc_tol):
    """Fuel with s_cr solved for the target time and, for a hybrid (``balance``), x for the SOC
    balance; inf where either cannot be met. Returns (fuel, s_cr, x, time, soc_end, recuperated,
    simulations)."""
    st, s_cr, t, f, n = solve_cruise_end(veh, sec, length, p_va, q, target_t, max_steps, t_tol, x_tol,
                                         max_iter, 0.0, soc0)
    if st != SEARCH_OK:
        return math.inf, s_cr, 0.0, t, soc0, 0.0, n
    if not balance:
        return f, s_cr, 0.0, t, soc0, 0.0, n
    st, x, t, f, soc_end, e_rec, k = balance_soc(veh, sec, length, p_va, s_cr, q, soc0, max_steps, soc_tol,
                                                 1e-9, max_iter)
    if st != SEARCH_OK:
        return math.inf, s_cr, x, t, soc_end, e_rec, n + k
    return f, s_cr, x, t, soc_end, e_rec, n + k


@jit
def optimise_section(veh, sec, length, q, target_t, soc0, balance, max_steps, p_floor, p_ceil, p_tol, t_tol,
                     x_tol, max_iter, soc_tol):
    """Fuel-optimal p_va by golden-section search; in each evaluation s_cr by bisection for the
    time and, for a hybrid, x by bisection for the SOC balance (paper eqs. 7 and 10).

    Returns (status, p_va, s_cr, x, time, fuel, soc_end, recuperated, simulations, iterations).
    """
    st, a, b, n = feasible_p_range(veh, sec, length, q, target_t, max_steps, p_floor, p_ceil, p_tol,
                                   max_iter)
    if st != SEARCH_OK:
        return st, a, length, 0.0, math.nan, math.nan, soc0, 0.0, n, 0
    c = b - INV_PHI * (b - a)
    d = a + INV_PHI * (b - a)
    fc, sc, xc, tc, zc, ec, k = fuel_at(veh, sec, length, c, q, target_t, soc0, balance, max_steps, t_tol, x_tol,
                                        max_iter, soc_tol)
    n += k
    fd, sd, xd, td, zd, ed, k = fuel_at(veh, sec, length, d, q, target_t, soc0, balance, max_steps, t_tol, x_tol,
                                        max_iter, soc_tol)
    n += k
    it = 0
    while b - a > p_tol and it < max_iter:
        it += 1
        if fc <= fd:
            b, d, fd, sd, xd, td, zd, ed = d, c, fc, sc, xc, tc, zc, ec
            c = b - INV_PHI * (b - a)
            fc, sc, xc, tc, zc, ec, k = fuel_at(veh, sec, length, c, q, target_t, soc0, balance, max_steps, t_tol,
                                                x_tol, max_iter, soc_tol)
        else:
            a, c, fc, sc, xc, tc, zc, ec = c, d, fd, sd, xd, td, zd, ed
            d = a + INV_PHI * (b - a)
            fd, sd, xd, td, zd, ed, k = fuel_at(veh, sec, length, d, q, target_t, soc0, balance, max_steps, t_tol,
                                                x_tol, max_iter, soc_tol)
        n += k
    # the bracket ends are evaluated too: the optimum may sit on a bound (e.g. p_max)
    best = (c, fc, sc, xc, tc, zc, ec)
    if fd < best[1]:
        best = (d, fd, sd, xd, td, zd, ed)
    for p in (a, b):
        f, s_, x_, t_, z_, e_, k = fuel_at(veh, sec, length, p, q, target_t, soc0, balance, max_steps, t_tol,
                                           x_tol, max_iter, soc_tol)
        n += k
        if f < best[1]:
            best = (p, f, s_, x_, t_, z_, e_)
    p, f, s_cr, x, t, z, e = best
    if not math.isfinite(f):
        # every candidate failed: on time (INFEASIBLE) or, for a hybrid, on the SOC balance
        st = SEARCH_INFEASIBLE
        if balance and abs(t - target_t) <= t_tol:
            st = SEARCH_SOC_LOW if z < soc0 else SEARCH_SOC_HIGH
        return st, p, s_cr, x, t, f, z, e, n, it
    return SEARCH_OK, p, s_cr, x, t, f, z, e, n, it


@jit
def optimise_braking(veh, sec, length, target_t, soc0, max_steps, p_floor, p_tol, q_tol, t_tol, x_tol, max_iter,
                     soc_tol):
    """Hybrid 2 (paper eq. 11): golden-section search on the braking-force factor q around the
    Hybrid 1 problem. q runs from the gentlest braking that still meets the time to 1.

    Returns (status, q, p_va, s_cr, x, time, fuel, soc_end, recuperated, simulations).
    """
    # gentlest feasible braking: the fastest run (p_va = 1, no coasting) must still make the time
    lo, hi = p_floor, 1.0
    n = 0
    st, t_hi = _no_coast_time(veh, sec, length, 1.0, hi, max_steps)
    n += 1
    if st != OK or t_hi > target_t:
        return SEARCH_INFEASIBLE, 1.0, 1.0, length, 0.0, t_hi, math.inf, soc0, 0.0, n
    st, t_lo = _no_coast_time(veh, sec, length, 1.0, lo, max_steps)
    n += 1
    if st == OK and t_lo <= target_t:
        hi = lo
    for _ in range(max_iter):
        if hi - lo <= q_tol:
            break
        mid = 0.5 * (lo + hi)
        st, t = _no_coast_time(veh, sec, length, 1.0, mid, max_steps)
        n += 1
        if st == OK and t <= target_t:
            hi = mid
        else:
            lo = mid
    a, b = hi, 1.0
    c = b - INV_PHI * (b - a)
    d = a + INV_PHI * (b - a)
    rc = optimise_section(veh, sec, length, c, target_t, soc0, True, max_steps, p_floor, 1.0, p_tol, t_tol, x_tol,
                          max_iter, soc_tol)
    rd = optimise_section(veh, sec, length, d, target_t, soc0, True, max_steps, p_floor, 1.0, p_tol, t_tol, x_tol,
                          max_iter, soc_tol)
    n += rc[8] + rd[8]
    fc = rc[5] if rc[0] == SEARCH_OK else math.inf
    fd = rd[5] if rd[0] == SEARCH_OK else math.inf
    it = 0
    while b - a > q_tol and it < max_iter:
        it += 1
        if fc <= fd:
            b, d, fd, rd = d, c, fc, rc
            c = b - INV_PHI * (b - a)
            rc = optimise_section(veh, sec, length, c, target_t, soc0, True, max_steps, p_floor, 1.0, p_tol, t_tol,
                                  x_tol, max_iter, soc_tol)
            n += rc[8]
            fc = rc[5] if rc[0] == SEARCH_OK else math.inf
        else:
            a, c, fc, rc = c, d, fd, rd
            d = a + INV_PHI * (b - a)
            rd = optimise_section(veh, sec, length, d, target_t, soc0, True, max_steps, p_floor, 1.0, p_tol, t_tol,
                                  x_tol, max_iter, soc_tol)
            n += rd[8]
            fd = rd[5] if rd[0] == SEARCH_OK else math.inf
    # q = 1 (full braking, Hybrid 1) is a candidate too: the search never does worse than it
    r1 = optimise_section(veh, sec, length, 1.0, target_t, soc0, True, max_steps, p_floor, 1.0, p_tol, t_tol, x_tol,
                          max_iter, soc_tol)
    n += r1[8]
    q_best, r_best, f_best = 1.0, r1, (r1[5] if r1[0] == SEARCH_OK else math.inf)
    if fc < f_best:
        q_best, r_best, f_best = c, rc, fc
    if fd < f_best:
        q_best, r_best, f_best = d, rd, fd
    if not math.isfinite(f_best):
        return r_best[0], q_best, r_best[1], r_best[2], r_best[3], r_best[4], f_best, r_best[6], r_best[7], n
    return SEARCH_OK, q_best, r_best[1], r_best[2], r_best[3], r_best[4], f_best, r_best[6], r_best[7], n
