"""Compiled searches of one subsection: s_cr by bisection, p_va by golden section (paper eq. 7).

Where that search meets the time with no candidate (it assumes time monotone in p_va and s_cr, and
on a descent steeper than the coasting equilibrium s_cr has no authority, so its p_va range is a
point) ``optimise_section`` brackets what is feasible instead: ``optimise_cruise_end`` (golden
section on s_cr, p_va solved for the time by ``p_for_time``), then ``path_crossing`` (a bisection
along a path from the fastest run to the slowest, which crosses every target in between). The
results of the paper's search are kept wherever it succeeds.

They never raise: each returns a named record (``kernels.params``: ``CruiseEnd``, ``PRange``,
``Balance``, ``Evaluation``, ``SearchResult``, ``BrakingResult``) with a status code of
``fastrail.kernels.codes`` that the Python layer turns into a message. Tolerances and caps come in one
:class:`~fastrail.kernels.params.SearchLimits` record (``fastrail.kernels.pack.pack_limits``). Keeping the nested searches in compiled code avoids ~10^3 Python calls per
subsection.

The bisections on s_cr reuse work: every run of one bisection has a cruise end at or above the
bracket's slow end, and up to the step in which that end first decided anything the runs are the
same, so each goes on from the state the run at the slow end saved there
(``kernels.section.simulate_from``) instead of from departure -- bit for bit the same times and
costs, the acceleration and the cruise up to the slow end not simulated again. And the searches that
need times only (the p_va range, a hybrid's s_cr bisection, Hybrid 2's q bisection) run on
``kernels.families.timing_record``: a hybrid's runs as the diesel's, the same trajectory at the
diesel's cost per step.

And each point of the golden section on p_va starts from its neighbours: s_cr falls as p_va grows,
so the cruise ends of the nearest evaluated points to either side bracket the new one's, and x
(a hybrid's balance) lies near theirs. ``solve_cruise_end_within`` bisects that bracket (the
paper's bisection, on a narrower bracket, its runs going on from near the cruise end),
``balance_soc_within`` runs the false position of ``balance_soc`` on it; both check the bracket
with its end runs and search the whole range where it is wrong. They find another root than the whole-range search, within the same
tolerances (``t_tol``, ``soc_tol``); an end of the final p_va bracket that was a point of the
search is not evaluated again. ``bench/bench_search.py`` counts the steps of all three forms.

A flag passed to a compiled callee is written ``bool(True)``, not ``True``: Numba compiles a callee
once per literal argument, so a bare constant would compile the whole call tree below it again
(``_bisect_p`` twice, Hybrid 2's searches a second time).
"""

import math

import numpy as np

from numba.extending import overload

from ._jit import jit, jit_inline
# every search that Python may call borrows the records' arrays first (kernels.borrow): its many runs then
# count no references
from .borrow import borrowed
from .families import timing_record
from .codes import (
    OK,
    SEARCH_EARLY,
    SEARCH_INFEASIBLE,
    SEARCH_OK,
    SEARCH_SIM_FAILED,
    SEARCH_SOC_HIGH,
    SEARCH_SOC_JUMP,
    SEARCH_SOC_LOW,
    SEARCH_NO_CANDIDATE,
    SEARCH_TIME_JUMP,
)
from .params import (Balance, BrakingResult, CruiseEnd, Crossing, DieselParams, Evaluation, PRange, SearchLimits,
                     SearchResult)
from .section import STATE_SIZE, run, run_from

INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0
X_MAX = 2.0  # x in (1, 2]: drive as at x = 1, recuperate the share 2 - x (kernels.section.simulate)


@jit
def solve_cruise_end(veh, sec, length, p_va, q, target_t, lim, x=0.0, soc0=0.5):
    """Cruise end s_cr [m] such that the running time equals ``target_t`` (bisection to ``lim.t_tol``
    or a bracket of ``lim.s_cr_tol_m``).

    Time falls as s_cr grows (coasting later). Returns a ``CruiseEnd``.
    SEARCH_INFEASIBLE: even without coasting the run is slower than the target;
    SEARCH_EARLY: even coasting from the end of the acceleration it arrives before the target;
    SEARCH_TIME_JUMP: the time jumps across the target (the bracket closed without meeting it).
    """
    veh, sec = borrowed(veh), borrowed(sec)
    max_steps, t_tol = lim.max_steps, lim.t_tol
    r = run(veh, sec, length, p_va, length, q, x, soc0, max_steps)
    if r.status != OK:
        return CruiseEnd(SEARCH_SIM_FAILED, length, r.time_s, r.cost, 1)
    if r.time_s > target_t + t_tol:
        return CruiseEnd(SEARCH_INFEASIBLE, length, r.time_s, r.cost, 1)
    if r.time_s >= target_t - t_tol:
        return CruiseEnd(SEARCH_OK, length, r.time_s, r.cost, 1)
    # every run below has a cruise end >= lo: it goes on from the state where the run at lo first
    # depended on its cruise end (the shared prefix: the acceleration, then the cruise up to lo)
    at_lo = np.zeros((1, STATE_SIZE))  # zeros: no state yet
    trial = np.zeros((1, STATE_SIZE))
    r = run_from(veh, sec, length, p_va, 0.0, q, x, soc0, max_steps, trial, at_lo)
    if r.status != OK:
        return CruiseEnd(SEARCH_SIM_FAILED, 0.0, r.time_s, r.cost, 2)
    if r.time_s < target_t - t_tol:
        return CruiseEnd(SEARCH_EARLY, 0.0, r.time_s, r.cost, 2)
    return _bisect_cruise_end(veh, sec, length, p_va, q, target_t, lim, x, soc0, 0.0, length, r.time_s, r.cost,
                              int(2), at_lo, trial)


@jit_inline
def _bisect_cruise_end(veh, sec, length, p_va, q, target_t, lim, x, soc0, lo, hi, t_lo, cost_lo, n, at_lo, trial):
    """``solve_cruise_end``'s bisection on [lo, hi] (the time at ``lo`` is ``t_lo`` >= the target, with
    ``cost_lo`` and its state in ``at_lo``; at ``hi`` <= the target) after ``n`` runs."""
    max_steps, t_tol = lim.max_steps, lim.t_tol
    best_x, best_t, best_f = lo, t_lo, cost_lo
    for _ in range(lim.max_iter):
        mid = 0.5 * (lo + hi)
        r = run_from(veh, sec, length, p_va, mid, q, x, soc0, max_steps, at_lo, trial)
        n += 1
        if r.status != OK:
            return CruiseEnd(SEARCH_SIM_FAILED, mid, r.time_s, r.cost, n)
        if abs(r.time_s - target_t) < abs(best_t - target_t):
            best_x, best_t, best_f = mid, r.time_s, r.cost
        if abs(r.time_s - target_t) <= t_tol:
            break
        if r.time_s > target_t:
            lo = mid
            at_lo, trial = trial, at_lo
        else:
            hi = mid
        if hi - lo <= lim.s_cr_tol_m:
            break
    if abs(best_t - target_t) > t_tol:
        # the bracket closed on a jump of the time (or the iterations ran out): not met
        return CruiseEnd(SEARCH_TIME_JUMP, best_x, best_t, best_f, n)
    return CruiseEnd(SEARCH_OK, best_x, best_t, best_f, n)


@jit
def solve_cruise_end_within(veh, sec, length, p_va, q, target_t, lim, x, soc0, s_lo, s_hi):
    """:func:`solve_cruise_end` where the cruise end is known to lie in [``s_lo``, ``s_hi``] (the
    golden section's neighbours: s_cr falls as p_va grows): the run at ``s_lo`` from departure, the
    run at ``s_hi`` from its state, then the same bisection on the bracket, every run going on from
    the state at its slow end -- the bracket is narrow, and its runs start near the cruise end.

    The bracket is checked, not trusted: where a run shows the root outside it (time not monotone in
    p_va), where the time jumps inside it, or where a run fails, the search is
    :func:`solve_cruise_end`'s on the whole range. Another root than that search's, within the same
    ``lim.t_tol``. Returns a ``CruiseEnd``; its ``simulations`` count both.
    """
    veh, sec = borrowed(veh), borrowed(sec)
    if s_lo <= 0.0 and s_hi >= length:
        return solve_cruise_end(veh, sec, length, p_va, q, target_t, lim, x, soc0)
    s_lo, s_hi = max(s_lo, 0.0), min(s_hi, length)
    max_steps, t_tol = lim.max_steps, lim.t_tol
    at_lo = np.zeros((1, STATE_SIZE))  # zeros: no state yet
    trial = np.zeros((1, STATE_SIZE))
    r = run_from(veh, sec, length, p_va, s_lo, q, x, soc0, max_steps, trial, at_lo)
    n = 1
    if r.status == OK and abs(r.time_s - target_t) <= t_tol:
        return CruiseEnd(SEARCH_OK, s_lo, r.time_s, r.cost, n)
    if r.status == OK and r.time_s > target_t and s_hi > s_lo:
        t_lo, cost_lo = r.time_s, r.cost
        r = run_from(veh, sec, length, p_va, s_hi, q, x, soc0, max_steps, at_lo, trial)
        n += 1
        if r.status == OK and abs(r.time_s - target_t) <= t_tol:
            return CruiseEnd(SEARCH_OK, s_hi, r.time_s, r.cost, n)
        if r.status == OK and r.time_s < target_t:
            ce = _bisect_cruise_end(veh, sec, length, p_va, q, target_t, lim, x, soc0, s_lo, s_hi, t_lo, cost_lo, n,
                                    at_lo, trial)
            if ce.status == SEARCH_OK:
                return ce
            n = ce.simulations
    ce = solve_cruise_end(veh, sec, length, p_va, q, target_t, lim, x, soc0)
    return CruiseEnd(ce.status, ce.s_cr_m, ce.time_s, ce.cost, ce.simulations + n)


@jit_inline
def _no_coast_time(veh, sec, length, p_va, q, max_steps):
    r = run(veh, sec, length, p_va, length, q, 0.0, 0.5, max_steps)
    return r.status, r.time_s


@jit_inline
def _coast_at_once_time(veh, sec, length, p_va, q, max_steps):
    r = run(veh, sec, length, p_va, 0.0, q, 0.0, 0.5, max_steps)
    return r.status, r.time_s


@jit_inline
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
def feasible_p_range(veh, sec, length, q, target_t, lim):
    """[p_min, p_max] within [``lim.p_floor``, ``lim.p_ceil``]: the desired-speed fractions for which
    s_cr can meet ``target_t``.

    p_min: slowest v_d that still makes the time without coasting; p_max: fastest v_d for which
    coasting right after the acceleration is not already too early. Returns a ``PRange``.
    """
    veh, sec = borrowed(veh), borrowed(sec)
    max_steps, p_floor, p_ceil = lim.max_steps, lim.p_floor, lim.p_ceil
    veh = timing_record(veh)  # times only: a hybrid's runs as the diesel's, at its cost per step
    st, t_ceil = _no_coast_time(veh, sec, length, p_ceil, q, max_steps)
    if st != OK:
        return PRange(SEARCH_SIM_FAILED, p_ceil, p_ceil, 1)
    if t_ceil > target_t:
        return PRange(SEARCH_INFEASIBLE, p_ceil, p_ceil, 1)
    n = 1
    st, t_floor = _no_coast_time(veh, sec, length, p_floor, q, max_steps)
    n += 1
    if st != OK:
        return PRange(SEARCH_SIM_FAILED, p_floor, p_floor, n)
    if t_floor <= target_t:
        p_min = p_floor
    else:
        st, p_min, k = _bisect_p(veh, sec, length, q, target_t, max_steps, p_floor, p_ceil, bool(False),
                                 lim.p_tol, lim.max_iter)
        n += k
        if st != OK:
            return PRange(st, p_min, p_min, n)
    st, t_c = _coast_at_once_time(veh, sec, length, p_ceil, q, max_steps)
    n += 1
    if st != OK:
        return PRange(SEARCH_SIM_FAILED, p_min, p_ceil, n)
    if t_c >= target_t:
        p_max = p_ceil
    else:
        st, p_max, k = _bisect_p(veh, sec, length, q, target_t, max_steps, p_min, p_ceil, bool(True),
                                 lim.p_tol, lim.max_iter)
        n += k
        if st != OK:
            return PRange(st, p_min, p_max, n)
        if p_max < p_min:
            p_max = p_min
    return PRange(SEARCH_OK, p_min, p_max, n)


@jit_inline  # copied into its callers: as a function it compiled once per literal status and count
def _balance(status, x, r, n):
    return Balance(status, x, r.time_s, r.cost, r.soc_end, r.recuperated_j, n)


@jit
def balance_soc(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal=-1.0):
    """Boosting factor x in [-1, 1] with SOC(end) = SOC(start) to ``lim.soc_tol`` (or an x bracket of
    ``lim.x_tol``): the paper's balance per subsection; where even pure M/G drive (x = 1) ends above
    the start (a long descent), x in (1, ``X_MAX``]: the M/G drives as at x = 1 and recuperates only
    the share 2 - x of what it could, the friction brake taking the surplus.

    SOC(end) falls monotonically as x grows. A bracketed root search on [-1, 1] (or [1, 2]): false position
    with the Illinois correction, which keeps the bisection's guarantee (the bracket always holds
    the root) but needs ~6 simulations instead of ~20, because SOC(end) is close to linear in x.
    ``soc_goal`` >= 0: SOC(end) = soc_goal instead (a deficit carried from an earlier subsection is
    recovered). Returns a ``Balance``.
    """
    veh, sec = borrowed(veh), borrowed(sec)
    max_steps, soc_tol = lim.max_steps, lim.soc_tol
    goal = soc0 if soc_goal < 0.0 else soc_goal
    r = run(veh, sec, length, p_va, s_cr, q, -1.0, soc0, max_steps)
    if r.status != OK:
        return _balance(SEARCH_SIM_FAILED, -1.0, r, 1)
    if r.soc_end < goal - soc_tol:
        return _balance(SEARCH_SOC_LOW, -1.0, r, 1)
    if r.soc_end <= goal + soc_tol:
        return _balance(SEARCH_OK, -1.0, r, 1)
    lo, f_lo = -1.0, r.soc_end - goal  # f > 0: SOC ends too high, x too small
    r = run(veh, sec, length, p_va, s_cr, q, 1.0, soc0, max_steps)
    if r.status != OK:
        return _balance(SEARCH_SIM_FAILED, 1.0, r, 2)
    n = 2
    if r.soc_end > goal + soc_tol:
        # even pure M/G drive ends above the start (a long descent): recuperate less, x in (1, 2]
        lo, f_lo = 1.0, r.soc_end - goal
        r = run(veh, sec, length, p_va, s_cr, q, X_MAX, soc0, max_steps)
        n = 3
        if r.status != OK:
            return _balance(SEARCH_SIM_FAILED, X_MAX, r, n)
        if r.soc_end > goal + soc_tol:
            return _balance(SEARCH_SOC_HIGH, X_MAX, r, n)
        if r.soc_end >= goal - soc_tol:
            return _balance(SEARCH_OK, X_MAX, r, n)
        hi, f_hi = X_MAX, r.soc_end - goal
    elif r.soc_end >= goal - soc_tol:
        return _balance(SEARCH_OK, 1.0, r, 2)
    else:
        hi, f_hi = 1.0, r.soc_end - goal
    return _balance_between(veh, sec, length, p_va, s_cr, q, soc0, lim, goal, lo, f_lo, hi, f_hi, r, n)


@jit_inline
def _balance_between(veh, sec, length, p_va, s_cr, q, soc0, lim, goal, lo, f_lo, hi, f_hi, r, n):
    """``balance_soc``'s root search on a bracket [lo, hi] of x with f = SOC(end) - goal > 0 at lo
    and < 0 at hi, after ``n`` simulations (``r``: the last)."""
    side = 0
    x = 0.0
    for _ in range(lim.max_iter):
        x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not (lo < x < hi):
            x = 0.5 * (lo + hi)
        r = run(veh, sec, length, p_va, s_cr, q, x, soc0, lim.max_steps)
        n += 1
        if r.status != OK:
            return _balance(SEARCH_SIM_FAILED, x, r, n)
        f = r.soc_end - goal
        if abs(f) <= lim.soc_tol or hi - lo <= lim.x_tol:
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
    if abs(r.soc_end - goal) > lim.soc_tol:
        # the bracket closed on a jump of SOC(end) (or the iterations ran out): not balanced
        return _balance(SEARCH_SOC_JUMP, x, r, n)
    return _balance(SEARCH_OK, x, r, n)


@jit
def balance_soc_within(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal, x_lo, x_hi):
    """:func:`balance_soc` where x is expected in [``x_lo``, ``x_hi``] (the golden section's
    neighbours): the runs at both ends, then the same root search in between, on a narrower bracket.
    Checked, not trusted: where an end shows the root outside (SOC(end) is monotone
    in x, x need not be in p_va) or a run fails, :func:`balance_soc` on the whole range. Another
    root than that search's, within the same ``lim.soc_tol``. Returns a ``Balance``."""
    veh, sec = borrowed(veh), borrowed(sec)
    if x_lo <= -1.0 and x_hi >= 1.0:
        return balance_soc(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal)
    goal = soc0 if soc_goal < 0.0 else soc_goal
    soc_tol = lim.soc_tol
    x_lo, x_hi = max(x_lo, -1.0), min(x_hi, X_MAX)
    r = run(veh, sec, length, p_va, s_cr, q, x_lo, soc0, lim.max_steps)
    n = 1
    if r.status == OK and abs(r.soc_end - goal) <= soc_tol:
        return _balance(SEARCH_OK, x_lo, r, n)
    if r.status == OK and r.soc_end > goal and x_hi > x_lo:
        f_lo = r.soc_end - goal
        r = run(veh, sec, length, p_va, s_cr, q, x_hi, soc0, lim.max_steps)
        n += 1
        if r.status == OK and abs(r.soc_end - goal) <= soc_tol:
            return _balance(SEARCH_OK, x_hi, r, n)
        if r.status == OK and r.soc_end < goal:
            bs = _balance_between(veh, sec, length, p_va, s_cr, q, soc0, lim, goal, x_lo, f_lo, x_hi,
                                  r.soc_end - goal, r, n)
            if bs.status == SEARCH_OK:
                return bs
            n = bs.simulations
    bs = balance_soc(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal)
    return Balance(bs.status, bs.x, bs.time_s, bs.cost, bs.soc_end, bs.recuperated_j, bs.simulations + n)


def _balance_of(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal, x_lo, x_hi):
    """:func:`balance_soc_within`; in kernels, for the hydro-mechanic diesel's record, a
    ``SEARCH_SIM_FAILED`` that never runs, so that family compiles no balance: the Python layer asks
    a balance of active hybrids (``HybridParams``) and, inside Hybrid 2's search on q, of the vehicles
    with an electric brake (the simple family), never of a diesel (it cannot search q)."""
    return balance_soc_within(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal, x_lo, x_hi)


@overload(_balance_of, inline="always")  # its one call copied into fuel_at: no kernel of its own
def _balance_of_compiled(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal, x_lo, x_hi):
    if getattr(veh, "instance_class", None) is DieselParams:
        def impl(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal, x_lo, x_hi):
            return Balance(SEARCH_SIM_FAILED, x_lo, math.nan, math.inf, soc0, 0.0, 0)
    else:
        def impl(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal, x_lo, x_hi):
            return balance_soc_within(veh, sec, length, p_va, s_cr, q, soc0, lim, soc_goal, x_lo, x_hi)
    return impl


@jit
def fuel_at(veh, sec, length, p_va, q, target_t, soc0, balance, lim, soc_goal=-1.0, s_lo=0.0, s_hi=math.inf,
            x_lo=-1.0, x_hi=X_MAX):
    """Fuel with s_cr solved for the target time and, for a hybrid (``balance``), x for the SOC
    balance; cost inf where either cannot be met. Returns an ``Evaluation``; without ``balance``
    x = 0 and (soc_end, recuperated) = (soc0, 0). [``s_lo``, ``s_hi``] and [``x_lo``, ``x_hi``]:
    where the cruise end and x are expected (:func:`solve_cruise_end_within`,
    :func:`balance_soc_within`; the defaults: anywhere)."""
    veh, sec = borrowed(veh), borrowed(sec)
    # the record's own branch first: Numba compiles the callees in this order, and on a first run in
    # two processes (studies.first_run) the other process meanwhile puts the diesel's into the cache
    if not balance:
        ce = solve_cruise_end_within(veh, sec, length, p_va, q, target_t, lim, 0.0, soc0, s_lo, s_hi)
    else:
        # the time alone decides s_cr, and the cost comes from balance_soc: a hybrid's runs as the diesel's
        ce = solve_cruise_end_within(timing_record(veh), sec, length, p_va, q, target_t, lim, 0.0, soc0, s_lo, s_hi)
    if ce.status != SEARCH_OK:
        return Evaluation(math.inf, ce.s_cr_m, 0.0, ce.time_s, soc0, 0.0, ce.simulations)
    if not balance:
        return Evaluation(ce.cost, ce.s_cr_m, 0.0, ce.time_s, soc0, 0.0, ce.simulations)
    bs = _balance_of(veh, sec, length, p_va, ce.s_cr_m, q, soc0, lim, soc_goal, x_lo, x_hi)
    n = ce.simulations + bs.simulations
    if bs.status != SEARCH_OK:
        return Evaluation(math.inf, ce.s_cr_m, bs.x, bs.time_s, bs.soc_end, bs.recuperated_j, n)
    return Evaluation(bs.cost, ce.s_cr_m, bs.x, bs.time_s, bs.soc_end, bs.recuperated_j, n)


P_RES = 1e-12  # [-] p_va and path brackets narrower than this have closed on a jump of the time


@jit
def p_for_time(veh, sec, length, s_cr, q, target_t, lim):
    """p_va in [``lim.p_floor``, ``lim.p_ceil``] at which the run with cruise end ``s_cr`` meets
    ``target_t`` to ``lim.t_tol``. Returns a ``Crossing``.

    A bracketed root search (false position with the Illinois correction) on the bracket
    [p_floor, p_ceil], where the time crosses the target: it needs no monotone time in p_va (the
    bracket always holds a crossing; continuity gives one) and meets the time tolerance, not a
    p_va tolerance -- where s_cr has no authority (a descent on which coasting holds v_d with the
    brake) the time falls ~10^2 s per unit of p_va, and only p_va itself can meet it.
    SEARCH_INFEASIBLE: even p_ceil is too slow; SEARCH_EARLY: even p_floor is too fast;
    SEARCH_TIME_JUMP: the bracket closed on a jump of the time.
    """
    veh, sec = borrowed(veh), borrowed(sec)
    max_steps, t_tol = lim.max_steps, lim.t_tol
    r = run(veh, sec, length, lim.p_ceil, s_cr, q, 0.0, 0.5, max_steps)
    if r.status != OK:
        return Crossing(SEARCH_SIM_FAILED, lim.p_ceil, s_cr, r.time_s, r.cost, 1)
    if r.time_s > target_t + t_tol:
        return Crossing(SEARCH_INFEASIBLE, lim.p_ceil, s_cr, r.time_s, r.cost, 1)
    if r.time_s >= target_t - t_tol:
        return Crossing(SEARCH_OK, lim.p_ceil, s_cr, r.time_s, r.cost, 1)
    hi, f_hi = lim.p_ceil, r.time_s - target_t  # fast end: f < 0
    r = run(veh, sec, length, lim.p_floor, s_cr, q, 0.0, 0.5, max_steps)
    if r.status != OK:
        return Crossing(SEARCH_SIM_FAILED, lim.p_floor, s_cr, r.time_s, r.cost, 2)
    if r.time_s < target_t - t_tol:
        return Crossing(SEARCH_EARLY, lim.p_floor, s_cr, r.time_s, r.cost, 2)
    if r.time_s <= target_t + t_tol:
        return Crossing(SEARCH_OK, lim.p_floor, s_cr, r.time_s, r.cost, 2)
    lo, f_lo = lim.p_floor, r.time_s - target_t  # slow end: f > 0
    n = 2
    side = 0
    p = lo
    for _ in range(lim.max_iter):
        p = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not (lo < p < hi):
            p = 0.5 * (lo + hi)
        r = run(veh, sec, length, p, s_cr, q, 0.0, 0.5, max_steps)
        n += 1
        if r.status != OK:
            return Crossing(SEARCH_SIM_FAILED, p, s_cr, r.time_s, r.cost, n)
        f = r.time_s - target_t
        if abs(f) <= t_tol:
            return Crossing(SEARCH_OK, p, s_cr, r.time_s, r.cost, n)
        if f > 0.0:
            lo, f_lo = p, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = p, f
            if side == 1:
                f_lo *= 0.5
            side = 1
        if hi - lo <= P_RES:
            break
    return Crossing(SEARCH_TIME_JUMP, p, s_cr, r.time_s, r.cost, n)


@jit
def _path_point(u, length, p_floor, p_ceil, path):
    """(p_va, s_cr) at u in [0, 2] on a path from the fastest run (u = 0: p_ceil, no coasting) to the
    slowest (u = 2: p_floor, coasting at once). Path 0 first lowers p_va without coasting, then
    moves the cruise end back; path 1 first moves the cruise end back at p_ceil, then lowers p_va."""
    w = min(u, 1.0)
    v = max(u - 1.0, 0.0)
    if path == 0:
        return p_ceil + (p_floor - p_ceil) * w, length * (1.0 - v)
    return p_ceil + (p_floor - p_ceil) * v, length * (1.0 - w)


@jit
def path_crossing(veh, sec, length, q, target_t, lim, path):
    """A plan meeting ``target_t`` to ``lim.t_tol`` by bisection along ``_path_point``'s path
    ``path``: the running time is continuous along it and runs from the time-optimal time to the
    slowest the searches reach, so every target between them has a crossing, whatever the shape of
    the time in (p_va, s_cr). Returns a ``Crossing``; SEARCH_INFEASIBLE below the fastest,
    SEARCH_EARLY above the slowest, SEARCH_TIME_JUMP where the bisection closed on a jump."""
    veh, sec = borrowed(veh), borrowed(sec)
    max_steps, t_tol = lim.max_steps, lim.t_tol
    p, s_cr = _path_point(0.0, length, lim.p_floor, lim.p_ceil, path)
    r = run(veh, sec, length, p, s_cr, q, 0.0, 0.5, max_steps)
    n = 1
    if r.status != OK:
        return Crossing(SEARCH_SIM_FAILED, p, s_cr, r.time_s, r.cost, n)
    if abs(r.time_s - target_t) <= t_tol:
        return Crossing(SEARCH_OK, p, s_cr, r.time_s, r.cost, n)
    if r.time_s > target_t:
        return Crossing(SEARCH_INFEASIBLE, p, s_cr, r.time_s, r.cost, n)
    p, s_cr = _path_point(2.0, length, lim.p_floor, lim.p_ceil, path)
    r = run(veh, sec, length, p, s_cr, q, 0.0, 0.5, max_steps)
    n += 1
    if r.status != OK:
        return Crossing(SEARCH_SIM_FAILED, p, s_cr, r.time_s, r.cost, n)
    if abs(r.time_s - target_t) <= t_tol:
        return Crossing(SEARCH_OK, p, s_cr, r.time_s, r.cost, n)
    if r.time_s < target_t:
        return Crossing(SEARCH_EARLY, p, s_cr, r.time_s, r.cost, n)
    lo, hi = 0.0, 2.0  # lo: time below the target, hi: above
    for _ in range(lim.max_iter):
        mid = 0.5 * (lo + hi)
        p, s_cr = _path_point(mid, length, lim.p_floor, lim.p_ceil, path)
        r = run(veh, sec, length, p, s_cr, q, 0.0, 0.5, max_steps)
        n += 1
        if r.status != OK:
            return Crossing(SEARCH_SIM_FAILED, p, s_cr, r.time_s, r.cost, n)
        if abs(r.time_s - target_t) <= t_tol:
            return Crossing(SEARCH_OK, p, s_cr, r.time_s, r.cost, n)
        if r.time_s > target_t:
            hi = mid
        else:
            lo = mid
        if hi - lo <= P_RES:
            break
    return Crossing(SEARCH_TIME_JUMP, p, s_cr, r.time_s, r.cost, n)


@jit
def _plan_cost(veh, sec, length, c, q, soc0, balance, lim, soc_goal):
    """The ``Evaluation`` of a plan ``c`` (a ``Crossing``) that meets the time: its cost, with x for
    the SOC balance of a hybrid (``balance``); cost inf where the time or the balance fails."""
    veh, sec = borrowed(veh), borrowed(sec)
    if c.status != SEARCH_OK:
        return Evaluation(math.inf, c.s_cr_m, 0.0, c.time_s, soc0, 0.0, c.simulations)
    if not balance:
        return Evaluation(c.cost, c.s_cr_m, 0.0, c.time_s, soc0, 0.0, c.simulations)
    bs = _balance_of(veh, sec, length, c.p_va, c.s_cr_m, q, soc0, lim, soc_goal, -1.0, X_MAX)  # the whole range
    n = c.simulations + bs.simulations
    cost = bs.cost if bs.status == SEARCH_OK else math.inf
    return Evaluation(cost, c.s_cr_m, bs.x, bs.time_s, bs.soc_end, bs.recuperated_j, n)


@jit
def _s_bound(veh, sec, length, p, q, target_t, lim, slow_low):
    """The end of the cruise-end range at desired-speed fraction ``p`` where its time crosses
    ``target_t`` (bisection on s_cr to max(s_cr_tol_m, p_tol x length)); ``slow_low``: the lower
    bound, where p (p_ceil) becomes fast enough; else the upper one, where p (p_floor) becomes too
    fast. Returns (status, s, simulations)."""
    veh, sec = borrowed(veh), borrowed(sec)
    tol = max(lim.s_cr_tol_m, lim.p_tol * length)
    lo, hi = 0.0, length  # lo: slow side, hi: fast side (time falls as s_cr grows)
    at_lo = np.zeros((1, STATE_SIZE))  # the shared prefix, as in solve_cruise_end
    trial = np.zeros((1, STATE_SIZE))
    n = 0
    for _ in range(lim.max_iter):
        if hi - lo <= tol:
            break
        mid = 0.5 * (lo + hi)
        r = run_from(veh, sec, length, p, mid, q, 0.0, 0.5, lim.max_steps, at_lo, trial)
        n += 1
        if r.status != OK:
            return SEARCH_SIM_FAILED, mid, n
        if r.time_s > target_t:
            lo = mid
            at_lo, trial = trial, at_lo
        else:
            hi = mid
    return SEARCH_OK, (hi if slow_low else lo), n


@jit
def optimise_cruise_end(veh, sec, length, q, target_t, soc0, balance, lim, soc_goal=-1.0):
    """The p_va search turned around, for where it cannot meet the time (``optimise_section``'s
    fallback): golden section on the cruise end s_cr for minimum cost, p_va in every evaluation by
    ``p_for_time``. On a descent steeper than the coasting equilibrium coasting holds v_d with the
    brake, s_cr has (almost) no authority on the time and the p_va range meeting it shrinks to a
    point; along s_cr that range is wide. Returns a ``SearchResult`` (cost inf where nothing met
    the time). The s_cr range: where p_ceil is fast enough and p_floor slow enough."""
    veh, sec = borrowed(veh), borrowed(sec)
    max_steps, t_tol = lim.max_steps, lim.t_tol
    n = 0
    r = run(veh, sec, length, lim.p_ceil, 0.0, q, 0.0, 0.5, max_steps)
    n += 1
    a = 0.0
    if r.status == OK and r.time_s > target_t + t_tol:
        st, a, k = _s_bound(veh, sec, length, lim.p_ceil, q, target_t, lim, bool(True))
        n += k
    r = run(veh, sec, length, lim.p_floor, length, q, 0.0, 0.5, max_steps)
    n += 1
    b = length
    if r.status == OK and r.time_s < target_t - t_tol:
        st, b, k = _s_bound(veh, sec, length, lim.p_floor, q, target_t, lim, bool(False))
        n += k
    if b < a:
        return SearchResult(SEARCH_INFEASIBLE, lim.p_floor, a, 0.0, math.nan, math.inf, soc0, 0.0, n, 0)
    tol = max(lim.s_cr_tol_m, lim.p_tol * length)
    c = b - INV_PHI * (b - a)
    d = a + INV_PHI * (b - a)
    kc = p_for_time(veh, sec, length, c, q, target_t, lim)
    ec = _plan_cost(veh, sec, length, kc, q, soc0, balance, lim, soc_goal)
    kd = p_for_time(veh, sec, length, d, q, target_t, lim)
    ed = _plan_cost(veh, sec, length, kd, q, soc0, balance, lim, soc_goal)
    n += ec.simulations + ed.simulations
    it = 0
    while b - a > tol and it < lim.max_iter:
        it += 1
        if ec.cost <= ed.cost:
            b, d, ed, kd = d, c, ec, kc
            c = b - INV_PHI * (b - a)
            kc = p_for_time(veh, sec, length, c, q, target_t, lim)
            ec = _plan_cost(veh, sec, length, kc, q, soc0, balance, lim, soc_goal)
            n += ec.simulations
        else:
            a, c, ec, kc = c, d, ed, kd
            d = a + INV_PHI * (b - a)
            kd = p_for_time(veh, sec, length, d, q, target_t, lim)
            ed = _plan_cost(veh, sec, length, kd, q, soc0, balance, lim, soc_goal)
            n += ed.simulations
    k, best = kc, ec
    if ed.cost < best.cost:
        k, best = kd, ed
    for s_end in (a, b):
        ke = p_for_time(veh, sec, length, s_end, q, target_t, lim)
        e = _plan_cost(veh, sec, length, ke, q, soc0, balance, lim, soc_goal)
        n += e.simulations
        if e.cost < best.cost:
            k, best = ke, e
    st = SEARCH_OK if math.isfinite(best.cost) else SEARCH_INFEASIBLE
    return SearchResult(st, k.p_va, best.s_cr_m, best.x, best.time_s, best.cost, best.soc_end, best.recuperated_j,
                        n, it)


@jit
def optimise_section(veh, sec, length, q, target_t, soc0, balance, lim, soc_goal=-1.0):
    """Fuel-optimal p_va by golden-section search (to a bracket of ``lim.p_tol``); in each evaluation
    s_cr by bisection for the time and, for a hybrid (``balance``), x for the SOC balance (paper
    eqs. 7 and 10; to ``soc_goal`` if >= 0). Where no candidate meets the time, the fallbacks of the
    module docstring: every target between the time-optimal time and the slowest run (p_floor,
    coasting at once) is met. Returns a ``SearchResult``.

    The two halves are kernels of their own so that a caller in Python compiles the fallbacks only
    when a line needs them (``solve.sections.optimise_chunk``): they are most of a cold compile.
    """
    veh, sec = borrowed(veh), borrowed(sec)
    r = optimise_section_paper(veh, sec, length, q, target_t, soc0, balance, lim, soc_goal)
    if r.status != SEARCH_NO_CANDIDATE:
        return r
    return optimise_section_fallback(veh, sec, length, q, target_t, soc0, balance, lim, soc_goal, r)


X_MARGIN = 0.02  # [-] the x bracket beyond its neighbours' x (x need not be monotone in p_va)


@jit_inline
def _fuel_between(veh, sec, length, p, q, target_t, soc0, balance, lim, soc_goal, left, right):
    """``fuel_at`` at p between two evaluated neighbours (``Evaluation``s; cost inf: failed or none
    yet): s_cr falls as p_va grows, so the left one's cruise end bounds p's from above and the right
    one's from below; x within ``X_MARGIN`` of theirs. Both bounds are checked by the searches."""
    lk, rk = math.isfinite(left.cost), math.isfinite(right.cost)
    s_hi = left.s_cr_m if lk else length
    s_lo = right.s_cr_m if rk else 0.0
    x_lo, x_hi = -1.0, X_MAX
    if lk and rk:
        x_lo, x_hi = min(left.x, right.x) - X_MARGIN, max(left.x, right.x) + X_MARGIN
    elif lk:
        x_lo, x_hi = left.x - X_MARGIN, left.x + X_MARGIN
    elif rk:
        x_lo, x_hi = right.x - X_MARGIN, right.x + X_MARGIN
    return fuel_at(veh, sec, length, p, q, target_t, soc0, balance, lim, soc_goal, s_lo, s_hi, x_lo, x_hi)


@jit
def optimise_section_paper(veh, sec, length, q, target_t, soc0, balance, lim, soc_goal=-1.0):
    """The paper's search of :func:`optimise_section` alone; ``SEARCH_NO_CANDIDATE`` where none of its
    candidates meets the time (the best candidate in the record: the fallbacks start from it)."""
    veh, sec = borrowed(veh), borrowed(sec)
    pr = feasible_p_range(veh, sec, length, q, target_t, lim)
    n = pr.simulations
    if pr.status != SEARCH_OK:
        return SearchResult(pr.status, pr.p_min, length, 0.0, math.nan, math.nan, soc0, 0.0, n, 0)
    a, b = pr.p_min, pr.p_max
    # evaluations at the bracket ends (none yet: simulations 0) and at c, d; each new point is
    # evaluated between its neighbours (_fuel_between)
    ea = eb = Evaluation(math.inf, math.nan, math.nan, math.nan, soc0, 0.0, 0)
    c = b - INV_PHI * (b - a)
    d = a + INV_PHI * (b - a)
    ec = _fuel_between(veh, sec, length, c, q, target_t, soc0, balance, lim, soc_goal, ea, eb)
    n += ec.simulations
    ed = _fuel_between(veh, sec, length, d, q, target_t, soc0, balance, lim, soc_goal, ec, eb)
    n += ed.simulations
    it = 0
    while b - a > lim.p_tol and it < lim.max_iter:
        it += 1
        if ec.cost <= ed.cost:
            b, eb, d, ed = d, ed, c, ec
            c = b - INV_PHI * (b - a)
            ec = _fuel_between(veh, sec, length, c, q, target_t, soc0, balance, lim, soc_goal, ea, ed)
            n += ec.simulations
        else:
            a, ea, c, ec = c, ec, d, ed
            d = a + INV_PHI * (b - a)
            ed = _fuel_between(veh, sec, length, d, q, target_t, soc0, balance, lim, soc_goal, ec, eb)
            n += ed.simulations
    # the bracket ends are evaluated too: the optimum may sit on a bound (e.g. p_max); an end that
    # was a point of the search has its evaluation already
    p, best = c, ec
    if ed.cost < best.cost:
        p, best = d, ed
    if ea.simulations == 0:
        ea = _fuel_between(veh, sec, length, a, q, target_t, soc0, balance, lim, soc_goal, ea, ec)
        n += ea.simulations
    if ea.cost < best.cost:
        p, best = a, ea
    if eb.simulations == 0:
        eb = _fuel_between(veh, sec, length, b, q, target_t, soc0, balance, lim, soc_goal, ed, eb)
        n += eb.simulations
    if eb.cost < best.cost:
        p, best = b, eb
    if math.isfinite(best.cost):
        return SearchResult(SEARCH_OK, p, best.s_cr_m, best.x, best.time_s, best.cost, best.soc_end,
                            best.recuperated_j, n, it)
    if balance and abs(best.time_s - target_t) <= lim.t_tol:
        # the time was met, the SOC balance failed
        st = SEARCH_SOC_LOW if best.soc_end < (soc0 if soc_goal < 0.0 else soc_goal) else SEARCH_SOC_HIGH
        return SearchResult(st, p, best.s_cr_m, best.x, best.time_s, best.cost, best.soc_end, best.recuperated_j,
                            n, it)
    return SearchResult(SEARCH_NO_CANDIDATE, p, best.s_cr_m, best.x, best.time_s, best.cost, best.soc_end,
                        best.recuperated_j, n, it)


@jit
def optimise_section_fallback(veh, sec, length, q, target_t, soc0, balance, lim, soc_goal, prior):
    """The fallbacks of :func:`optimise_section` after the paper's search (``prior``, status
    ``SEARCH_NO_CANDIDATE``) met the time with no candidate."""
    veh, sec = borrowed(veh), borrowed(sec)
    n, it, p = prior.simulations, prior.iterations, prior.p_va
    # no candidate met the time (the search assumed time monotone in p_va and s_cr, or its p_va range
    # shrank below p_tol): bracket what is feasible instead -- the search along s_cr, then a crossing
    # on a path from the fastest to the slowest run, which exists for every target between them
    rb = optimise_cruise_end(veh, sec, length, q, target_t, soc0, balance, lim, soc_goal)
    n += rb.simulations
    if rb.status == SEARCH_OK:
        return SearchResult(SEARCH_OK, rb.p_va, rb.s_cr_m, rb.x, rb.time_s, rb.cost, rb.soc_end, rb.recuperated_j,
                            n, it + rb.iterations)
    st = SEARCH_TIME_JUMP
    for path in (0, 1):
        c = path_crossing(veh, sec, length, q, target_t, lim, path)
        n += c.simulations
        if c.status == SEARCH_INFEASIBLE or c.status == SEARCH_EARLY or c.status == SEARCH_SIM_FAILED:
            st = c.status
            break
        if c.status == SEARCH_OK:
            e = _plan_cost(veh, sec, length, c, q, soc0, balance, lim, soc_goal)
            n += e.simulations
            if math.isfinite(e.cost):
                return SearchResult(SEARCH_OK, c.p_va, e.s_cr_m, e.x, e.time_s, e.cost, e.soc_end, e.recuperated_j,
                                    n, it)
            st = SEARCH_SOC_LOW if e.soc_end < (soc0 if soc_goal < 0.0 else soc_goal) else SEARCH_SOC_HIGH
            return SearchResult(st, c.p_va, e.s_cr_m, e.x, e.time_s, e.cost, e.soc_end, e.recuperated_j, n, it)
    return SearchResult(st, p, prior.s_cr_m, prior.x, prior.time_s, prior.cost, prior.soc_end, prior.recuperated_j,
                        n, it)


@jit
def _section_cost(r):
    return r.cost if r.status == SEARCH_OK else math.inf


@jit_inline
def _hybrid_1_at(veh, sec, length, q, target_t, soc0, lim, soc_goal, fallback):
    # fallback None: a compile-time choice (Numba prunes a branch on an argument typed None), so a
    # caller that never needs the fallbacks never compiles them
    if fallback is None:
        return optimise_section_paper(veh, sec, length, q, target_t, soc0, bool(True), lim, soc_goal)
    return optimise_section(veh, sec, length, q, target_t, soc0, bool(True), lim, soc_goal)


@jit
def _needs_fallback(r, fallback):
    return fallback is None and r.status == SEARCH_NO_CANDIDATE


@jit
def optimise_braking(veh, sec, length, target_t, soc0, lim, soc_goal=-1.0, fallback=True):
    """Hybrid 2 (paper eq. 11): golden-section search on the braking-force factor q (to a bracket of
    ``lim.q_tol``) around the Hybrid 1 problem (``optimise_section`` with p_va up to 1). q runs from
    the gentlest braking that still meets the time (``lim.p_floor`` its floor too) to 1.

    ``fallback=None`` runs the paper's search alone at every q and returns ``SEARCH_NO_CANDIDATE`` as
    soon as one q has no candidate; the caller then runs it again with the fallbacks (``fallback=True``,
    the default). Where no q needs them both give the same result, bit for bit, and the variant
    without them compiles in far less time (``solve.sections.optimise_chunk``).

    Returns a ``BrakingResult``.
    """
    veh, sec = borrowed(veh), borrowed(sec)
    max_steps, q_tol = lim.max_steps, lim.q_tol
    tveh = timing_record(veh)  # the q bisection needs times only
    inner = SearchLimits(max_steps, lim.p_floor, 1.0, lim.p_tol, q_tol, lim.t_tol, lim.s_cr_tol_m, lim.x_tol,
                         lim.soc_tol, lim.max_iter)
    # gentlest feasible braking: the fastest run (p_va = 1, no coasting) must still make the time
    lo, hi = lim.p_floor, 1.0
    n = 0
    st, t_hi = _no_coast_time(tveh, sec, length, 1.0, hi, max_steps)
    n += 1
    if st != OK or t_hi > target_t:
        return BrakingResult(SEARCH_INFEASIBLE, 1.0, 1.0, length, 0.0, t_hi, math.inf, soc0, 0.0, n)
    st, t_lo = _no_coast_time(tveh, sec, length, 1.0, lo, max_steps)
    n += 1
    if st == OK and t_lo <= target_t:
        hi = lo
    for _ in range(lim.max_iter):
        if hi - lo <= q_tol:
            break
        mid = 0.5 * (lo + hi)
        st, t = _no_coast_time(tveh, sec, length, 1.0, mid, max_steps)
        n += 1
        if st == OK and t <= target_t:
            hi = mid
        else:
            lo = mid
    a, b = hi, 1.0
    c = b - INV_PHI * (b - a)
    d = a + INV_PHI * (b - a)
    rc = _hybrid_1_at(veh, sec, length, c, target_t, soc0, inner, soc_goal, fallback)
    rd = _hybrid_1_at(veh, sec, length, d, target_t, soc0, inner, soc_goal, fallback)
    n += rc.simulations + rd.simulations
    if _needs_fallback(rc, fallback) or _needs_fallback(rd, fallback):
        return BrakingResult(SEARCH_NO_CANDIDATE, 1.0, 1.0, length, 0.0, math.nan, math.inf, soc0, 0.0, n)
    fc = _section_cost(rc)
    fd = _section_cost(rd)
    it = 0
    while b - a > q_tol and it < lim.max_iter:
        it += 1
        if fc <= fd:
            b, d, fd, rd = d, c, fc, rc
            c = b - INV_PHI * (b - a)
            rc = _hybrid_1_at(veh, sec, length, c, target_t, soc0, inner, soc_goal, fallback)
            n += rc.simulations
            if _needs_fallback(rc, fallback):
                return BrakingResult(SEARCH_NO_CANDIDATE, 1.0, 1.0, length, 0.0, math.nan, math.inf, soc0, 0.0, n)
            fc = _section_cost(rc)
        else:
            a, c, fc, rc = c, d, fd, rd
            d = a + INV_PHI * (b - a)
            rd = _hybrid_1_at(veh, sec, length, d, target_t, soc0, inner, soc_goal, fallback)
            n += rd.simulations
            if _needs_fallback(rd, fallback):
                return BrakingResult(SEARCH_NO_CANDIDATE, 1.0, 1.0, length, 0.0, math.nan, math.inf, soc0, 0.0, n)
            fd = _section_cost(rd)
    # q = 1 (full braking, Hybrid 1) is a candidate too: the search never does worse than it
    r1 = _hybrid_1_at(veh, sec, length, 1.0, target_t, soc0, inner, soc_goal, fallback)
    n += r1.simulations
    if _needs_fallback(r1, fallback):
        return BrakingResult(SEARCH_NO_CANDIDATE, 1.0, 1.0, length, 0.0, math.nan, math.inf, soc0, 0.0, n)
    q_best, r, f_best = 1.0, r1, _section_cost(r1)
    if fc < f_best:
        q_best, r, f_best = c, rc, fc
    if fd < f_best:
        q_best, r, f_best = d, rd, fd
    st = SEARCH_OK if math.isfinite(f_best) else r.status
    return BrakingResult(st, q_best, r.p_va, r.s_cr_m, r.x, r.time_s, f_best, r.soc_end, r.recuperated_j, n)
