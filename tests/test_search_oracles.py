"""The compiled searches (``fastrail.kernels.search``) against oracles that say what they must achieve.

No search has a twin: each test states the search's goal and checks it with an oracle that knows
nothing of how the kernel searches -- ``scipy.optimize.brentq`` for a root, a brute-force scan for a
range or a minimum, ``scipy.optimize.minimize_scalar(method="bounded")`` for a minimum. Every oracle
evaluates the model through the kernel's own step loop (``kernels.section.run``), which
``tests/test_reference.py`` holds equal to the plain-Python twin; so a disagreement here is the
search's: a defect, or a property of the model it does not cope with (Hybrid 2's q, below).

The searches run with the production settings (``fastrail.SearchSettings()``). Every tolerance
below follows from those settings and from a local slope of the model that the oracle measures: a
search that stops at ``|time - target| <= t_tol`` can be ``t_tol / |dtime/ds_cr|`` away from the
root in s_cr, and ``|dcost/dtime| t_tol`` away from the cost at the exact time. Where the
tolerance needs a slope, ``SLOPE_MARGIN`` covers its change over the short distance between the
search's point and the oracle's. A golden section compares evaluations that each carry such an
error, so it cannot rank points closer in cost than twice it.

Cost: ~4 s warm (every brute-force run is cached per vehicle and subsection, ``case``).
"""

import functools
import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

import fastrail
from conftest import simple_vehicle
from fastrail.kernels.codes import (
    OK,
    SEARCH_EARLY,
    SEARCH_INFEASIBLE,
    SEARCH_NO_CANDIDATE,
    SEARCH_OK,
    SEARCH_SOC_LOW,
)
from fastrail.kernels.pack import max_steps_for, pack_limits, pack_section, pack_vehicle
from fastrail.kernels.search import (
    balance_soc,
    balance_soc_within,
    feasible_p_range,
    fuel_at,
    optimise_braking,
    optimise_section,
    solve_cruise_end,
    solve_cruise_end_within,
)
from fastrail.kernels.section import NO_COAST, run
from fastrail.track import KMH

S = fastrail.SearchSettings(method="paper")
SLOPE_MARGIN = 2.0  # a local slope may change by this factor between the search's point and the oracle's
ROUNDING = 1e-9  # relative: costs the search and the oracle take from the very same run agree to this
ROOT_XTOL = 1e-9  # the oracles' own root tolerance (s_cr [m], x [-]): far below every search tolerance

VT642 = fastrail.load_vehicle("vt642")
HYBRID = fastrail.load_vehicle("vt642-hybrid")
SIMPLE_REGEN = simple_vehicle(regen_fraction=0.3)
MAINTALBAHN = fastrail.load_track("maintalbahn")


def one_section(length_m, limit_kmh=100.0):
    track = fastrail.Track(stations_m=[0.0, length_m], speed_limits=[(0.0, length_m, limit_kmh * KMH)],
                           return_journey=False)
    return track.sections[0]


VEHICLES = {"vt642": VT642, "simple-regen": SIMPLE_REGEN, "hybrid": HYBRID}
SHORT = one_section(700.0)


def section_of(where):
    return SHORT if where == "short" else MAINTALBAHN.sections[where]


@functools.lru_cache(maxsize=None)
def case(vehicle, where, soc0=None):
    """The shared :class:`Case` (and its cached runs) of a vehicle name and a subsection (a Maintalbahn
    index or "short"); ``soc0`` defaults to the battery's start (0.5, unused, without one)."""
    v = VEHICLES[vehicle]
    if soc0 is None:
        soc0 = v.battery.soc_start if isinstance(v, fastrail.HybridVehicle) else 0.5
    return Case(v, section_of(where), soc0)


class Case:
    """One vehicle on one subsection: the packed records, the settings and cached runs of the kernel's
    step loop (the oracles ask for the same run many times)."""

    def __init__(self, vehicle, section, soc0=0.5):
        self.veh, self.sec, self.length = pack_vehicle(vehicle), pack_section(section), section.length_m
        self.lim = pack_limits(S, max_steps_for(section))
        self.soc0 = soc0
        self._runs = {}

    def run(self, p_va, s_cr, q=1.0, x=0.0):
        key = (p_va, s_cr, q, x)
        if key not in self._runs:
            r = run(self.veh, self.sec, self.length, p_va, s_cr, q, x, self.soc0, self.lim.max_steps)
            assert r.status == OK, key
            self._runs[key] = r
        return self._runs[key]

    def time(self, p_va, s_cr, q=1.0):
        return self.run(p_va, s_cr, q).time_s

    def no_coast_time(self, p_va, q=1.0):
        return self.time(p_va, self.length, q)

    def coast_at_once_time(self, p_va, q=1.0):
        return self.time(p_va, 0.0, q)

    def fastest_time(self):
        return self.no_coast_time(1.0)

    # --- the oracles

    def cruise_end(self, p_va, target, q=1.0):
        """s_cr with time(s_cr) = target, by brentq; the target between the no-coast and the
        coast-at-once time."""
        s = brentq(lambda s_cr: self.time(p_va, s_cr, q) - target, 0.0, self.length, xtol=ROOT_XTOL)
        # time is continuous in s_cr (the step is cut at s_cr): the root meets the target
        assert self.time(p_va, s, q) == pytest.approx(target, abs=1e-6), "time jumps across the target"
        return s

    def time_slope(self, p_va, s_cr, q=1.0, h=1.0):
        """d time / d s_cr [s/m] at s_cr (central difference over +-h, within [0, length])."""
        a, b = max(s_cr - h, 0.0), min(s_cr + h, self.length)
        return (self.time(p_va, b, q) - self.time(p_va, a, q)) / (b - a)

    def balanced_x(self, p_va, s_cr, q=1.0):
        """x with SOC_end(x) = SOC_start, by brentq on [-1, 1]."""
        return brentq(lambda x: self.run(p_va, s_cr, q, x).soc_end - self.soc0, -1.0, 1.0, xtol=ROOT_XTOL)

    def soc_slope(self, p_va, s_cr, x, q=1.0, h=1e-3):
        """d SOC_end / d x at x (central difference, within [-1, 1])."""
        a, b = max(x - h, -1.0), min(x + h, 1.0)
        return (self.run(p_va, s_cr, q, b).soc_end - self.run(p_va, s_cr, q, a).soc_end) / (b - a)

    def plan(self, p_va, target, balance, q=1.0):
        """(cost, s_cr, x) of p_va with the time met exactly and, with ``balance``, the SOC balanced
        exactly; cost inf where p_va cannot meet the time."""
        if not self.coast_at_once_time(p_va, q) >= target >= self.no_coast_time(p_va, q):
            return math.inf, math.nan, math.nan
        s_cr = self.cruise_end(p_va, target, q)
        x = self.balanced_x(p_va, s_cr, q) if balance else 0.0
        return self.run(p_va, s_cr, q, x).cost, s_cr, x

    def cost_slack(self, p_va, s_cr, x, balance, q=1.0, h=1.0):
        """How far the search's cost may lie from the exact plan's: |dcost/dtime| t_tol (the search
        meets the time only to t_tol) plus, with ``balance``, |dcost/dSOC_end| soc_tol (the balance
        only to soc_tol); the slopes by differences along s_cr and along x."""
        a, b = max(s_cr - h, 0.0), min(s_cr + h, self.length)
        ra, rb = self.run(p_va, a, q, x), self.run(p_va, b, q, x)
        slack = abs((rb.cost - ra.cost) / (rb.time_s - ra.time_s)) * S.time_tol_s
        if balance:
            xa, xb = max(x - 1e-3, -1.0), min(x + 1e-3, 1.0)
            ra, rb = self.run(p_va, s_cr, q, xa), self.run(p_va, s_cr, q, xb)
            slack += abs((rb.cost - ra.cost) / (rb.soc_end - ra.soc_end)) * S.soc_tol
        return SLOPE_MARGIN * slack


def grid_slope(grid, costs, p):
    """|d cost / d p| around p from the grid's neighbouring points (the steeper side)."""
    k = int(np.clip(np.searchsorted(grid, p), 1, len(grid) - 1))
    lo, hi = max(k - 1, 1), min(k + 1, len(grid) - 1)
    return max(abs((costs[j] - costs[j - 1]) / (grid[j] - grid[j - 1])) for j in range(lo, hi + 1))


# ---------------------------------------------------------------------------------------------
# solve_cruise_end: s_cr for the target time


@pytest.mark.parametrize("vehicle, where, p_va, share", [
    ("vt642", 0, 1.0, 0.5), ("vt642", 0, 0.6, 0.3), ("vt642", 8, 0.8, 0.7), ("vt642", 2, 0.9, 0.1),
    ("simple-regen", 0, 0.9, 0.5), ("simple-regen", 14, 0.7, 0.8), ("hybrid", 1, 0.8, 0.4),
])
def test_solve_cruise_end_meets_the_target_at_the_root(vehicle, where, p_va, share):
    """``share`` places the target between the no-coast (0) and the coast-at-once (1) time.

    Tolerance: the bisection stops at |time - target| <= t_tol (or a bracket of s_cr_tol_m), so its
    s_cr lies within t_tol / |dtime/ds_cr| (+ s_cr_tol_m) of the exact root; the slope is measured at
    the root, SLOPE_MARGIN covers its change over that distance."""
    c = case(vehicle, where)
    t_fast, t_slow = c.no_coast_time(p_va), c.coast_at_once_time(p_va)
    assert t_slow - t_fast > 10 * S.time_tol_s, "the case needs a range of times"
    target = t_fast + share * (t_slow - t_fast)
    x = 0.6 if vehicle == "hybrid" else 0.0  # time does not depend on x: any x gives the same s_cr
    ce = solve_cruise_end(c.veh, c.sec, c.length, p_va, 1.0, target, c.lim, x, c.soc0)
    assert ce.status == SEARCH_OK
    assert abs(ce.time_s - target) <= S.time_tol_s
    r = c.run(p_va, ce.s_cr_m, 1.0, x)  # the time and cost reported are those of the run at s_cr
    assert (ce.time_s, ce.cost) == (r.time_s, r.cost)
    root = c.cruise_end(p_va, target)
    slope = c.time_slope(p_va, root)
    assert slope < 0.0  # coasting later is faster
    assert abs(ce.s_cr_m - root) <= SLOPE_MARGIN * S.time_tol_s / abs(slope) + S.s_cr_tol_m


@pytest.mark.parametrize("vehicle, where, p_va", [("vt642", 0, 0.7), ("simple-regen", 6, 1.0),
                                                  ("hybrid", "short", 0.5)])
def test_solve_cruise_end_outside_the_reachable_times(vehicle, where, p_va):
    """No s_cr of a scan meets a target t_tol + 0.5 s outside [no-coast time, coast-at-once time]:
    INFEASIBLE below (too fast a target), EARLY above; a target within t_tol of the no-coast time
    needs no coasting at all."""
    c = case(vehicle, where)
    times = [c.time(p_va, s) for s in np.linspace(0.0, c.length, 21)]
    t_fast, t_slow = min(times), max(times)
    assert (t_fast, t_slow) == (c.no_coast_time(p_va), c.coast_at_once_time(p_va))
    margin = S.time_tol_s + 0.5
    for target, status in ((t_fast - margin, SEARCH_INFEASIBLE), (t_slow + margin, SEARCH_EARLY),
                           (t_fast + 0.5 * S.time_tol_s, SEARCH_OK)):
        ce = solve_cruise_end(c.veh, c.sec, c.length, p_va, 1.0, target, c.lim, 0.0, c.soc0)
        assert ce.status == status, target
    assert ce.s_cr_m == c.length and ce.simulations == 1


@pytest.mark.parametrize("vehicle, where, p_va, share", [
    ("vt642", 0, 0.6, 0.3), ("vt642", 8, 0.8, 0.7), ("simple-regen", 14, 0.7, 0.8), ("hybrid", 1, 0.8, 0.4),
])
def test_solve_cruise_end_within_a_bracket(vehicle, where, p_va, share):
    """Given a bracket of the root (the golden section's neighbours), the search meets the target
    to t_tol like the search over [0, length], at the root to the same tolerance, and in fewer runs
    where the bracket is narrow; given one that misses the root (on either side), it finds what the
    whole-range search finds, bit for bit; outside the reachable times it says so as that search does."""
    c = case(vehicle, where)
    t_fast, t_slow = c.no_coast_time(p_va), c.coast_at_once_time(p_va)
    target = t_fast + share * (t_slow - t_fast)
    x = 0.6 if vehicle == "hybrid" else 0.0
    cold = solve_cruise_end(c.veh, c.sec, c.length, p_va, 1.0, target, c.lim, x, c.soc0)
    root = c.cruise_end(p_va, target)
    tol = SLOPE_MARGIN * S.time_tol_s / abs(c.time_slope(p_va, root)) + S.s_cr_tol_m
    for lo, hi in ((root - 30.0, root + 40.0), (root - 0.5, root + 0.5), (0.0, root + 5.0), (root - 5.0, c.length)):
        ce = solve_cruise_end_within(c.veh, c.sec, c.length, p_va, 1.0, target, c.lim, x, c.soc0,
                                     max(lo, 0.0), min(hi, c.length))
        assert ce.status == SEARCH_OK and abs(ce.time_s - target) <= S.time_tol_s
        assert (ce.time_s, ce.cost) == (c.run(p_va, ce.s_cr_m, 1.0, x).time_s, c.run(p_va, ce.s_cr_m, 1.0, x).cost)
        assert abs(ce.s_cr_m - root) <= tol
        if hi - lo <= 100.0:
            assert ce.simulations < cold.simulations, (lo, hi)
    for lo, hi in ((root + 20.0, root + 60.0), (root - 60.0, root - 20.0), (root + 1.0, root + 1.0)):
        ce = solve_cruise_end_within(c.veh, c.sec, c.length, p_va, 1.0, target, c.lim, x, c.soc0, lo, hi)
        assert ce[:4] == cold[:4] and ce.simulations > cold.simulations
    for target, status in ((t_fast - 1.0, SEARCH_INFEASIBLE), (t_slow + 1.0, SEARCH_EARLY)):
        ce = solve_cruise_end_within(c.veh, c.sec, c.length, p_va, 1.0, target, c.lim, x, c.soc0,
                                     0.25 * c.length, 0.75 * c.length)
        assert ce.status == status


@pytest.mark.parametrize("where, p_va, share, soc0", [(12, 0.7, None, 0.5), (2, 0.8, 0.5, None)])
def test_balance_soc_within_a_bracket(where, p_va, share, soc0):
    """Given a bracket of the balancing x, the search balances the SOC to soc_tol at the root (to
    the same tolerance as ``balance_soc``) in fewer runs; given one that misses it, it finds what
    ``balance_soc`` finds, bit for bit."""
    c = case("hybrid", where, soc0)
    s_cr = NO_COAST if share is None else share * c.length
    cold = balance_soc(c.veh, c.sec, c.length, p_va, s_cr, 1.0, c.soc0, c.lim)
    root = c.balanced_x(p_va, s_cr)
    tol = SLOPE_MARGIN * S.soc_tol / abs(c.soc_slope(p_va, s_cr, root)) + c.lim.x_tol
    for lo, hi in ((root - 0.02, root + 0.02), (root - 0.1, root + 0.01)):
        b = balance_soc_within(c.veh, c.sec, c.length, p_va, s_cr, 1.0, c.soc0, c.lim, -1.0, lo, hi)
        assert b.status == SEARCH_OK and abs(b.soc_end - c.soc0) <= S.soc_tol
        r = c.run(p_va, s_cr, 1.0, b.x)
        assert (b.soc_end, b.cost, b.time_s) == (r.soc_end, r.cost, r.time_s)
        assert abs(b.x - root) <= tol
        assert b.simulations < cold.simulations
    for lo, hi in ((root + 0.05, root + 0.1), (root - 0.1, root - 0.05)):
        b = balance_soc_within(c.veh, c.sec, c.length, p_va, s_cr, 1.0, c.soc0, c.lim, -1.0, lo, hi)
        assert b[:6] == cold[:6] and b.simulations > cold.simulations


@pytest.mark.parametrize("vehicle, where, p_va", [("hybrid", "short", 0.5), ("vt642", 0, 0.7)])
def test_time_is_continuous_in_s_cr_where_the_departure_acceleration_ends(vehicle, where, p_va):
    """The departure acceleration runs to v_d even past s_cr; reached there, the train coasts at once.
    It used to cruise one whole step first, so the time jumped (+11 ms on SHORT at p_va = 0.5, 11 x
    t_tol) where s_cr crossed the point v_d is reached, and the coast-at-once time was not the
    slowest. On a 0.25 m grid of s_cr no neighbour differs by more than the steepest slope seen
    elsewhere allows."""
    c = case(vehicle, where)
    grid = np.arange(0.0, min(c.length, 2000.0), 0.25)
    dt = np.abs(np.diff([c.time(p_va, s) for s in grid]))
    assert dt.max() <= SLOPE_MARGIN * np.quantile(dt, 0.99)


# ---------------------------------------------------------------------------------------------
# feasible_p_range: the p_va for which some s_cr meets the target


P_SCAN = np.linspace(S.p_floor, 1.0, 191)  # steps of 0.005


@pytest.mark.parametrize("vehicle, where, factor", [
    ("vt642", 0, 1.1), ("vt642", 6, 1.1), ("vt642", 2, 1.25), ("simple-regen", 6, 1.1), ("simple-regen", 9, 1.25),
    ("hybrid", "short", 1.2),
])
def test_feasible_p_range_is_the_scanned_range(vehicle, where, factor):
    """p_va is feasible where the no-coast time <= target <= the coast-at-once time. Every scanned
    p_va inside [p_min, p_max] is feasible, and none outside it by more than p_tol (the bisections'
    final bracket; p_min is taken from the feasible side of its bracket, p_max likewise)."""
    c = case(vehicle, where)
    target = factor * c.fastest_time()
    pr = feasible_p_range(c.veh, c.sec, c.length, 1.0, target, c.lim)
    assert pr.status == SEARCH_OK and S.p_floor <= pr.p_min < pr.p_max <= 1.0
    feasible = np.array([c.no_coast_time(p) <= target <= c.coast_at_once_time(p) for p in P_SCAN])
    assert feasible.sum() >= 2
    inside = (P_SCAN >= pr.p_min) & (P_SCAN <= pr.p_max)
    assert feasible[inside].all()
    assert (P_SCAN[feasible] >= pr.p_min - S.p_tol).all() and (P_SCAN[feasible] <= pr.p_max + S.p_tol).all()
    # the ends themselves
    assert c.no_coast_time(pr.p_min) <= target and c.coast_at_once_time(pr.p_max) >= target
    if pr.p_max < 1.0:
        assert c.coast_at_once_time(pr.p_max + S.p_tol) <= target


def test_feasible_p_range_infeasible():
    c = case("vt642", 1)
    target = 0.97 * c.fastest_time()
    assert all(c.no_coast_time(p) > target for p in P_SCAN)  # no p_va makes the time
    assert feasible_p_range(c.veh, c.sec, c.length, 1.0, target, c.lim).status == SEARCH_INFEASIBLE


# ---------------------------------------------------------------------------------------------
# optimise_section / fuel_at: the cheapest p_va


def p_range_oracle(c, target, q=1.0):
    """[p_lo, p_hi] by brentq: where the no-coast / the coast-at-once time crosses the target (the
    searched bounds where it does not), each moved inwards by twice brentq's tolerance so that it
    is feasible itself."""
    def root(time_of, default, inwards):
        f_floor, f_ceil = time_of(S.p_floor, q) - target, time_of(1.0, q) - target
        if f_floor * f_ceil > 0.0:
            return default
        return brentq(lambda p: time_of(p, q) - target, S.p_floor, 1.0, xtol=ROOT_XTOL) + 2 * inwards * ROOT_XTOL

    return root(c.no_coast_time, S.p_floor, 1.0), root(c.coast_at_once_time, 1.0, -1.0)


N_GRID = 41


@functools.lru_cache(maxsize=None)
def brute_force_optimum(vehicle, where, factor, balance):
    """The exact plan's cost over a grid of N_GRID p_va in the feasible range and by
    ``minimize_scalar(method="bounded")``: (grid, costs, scipy's result)."""
    c = case(vehicle, where)
    target = factor * c.fastest_time()
    p_lo, p_hi = p_range_oracle(c, target)
    grid = np.linspace(p_lo, p_hi, N_GRID)
    costs = np.array([c.plan(p, target, balance)[0] for p in grid])
    best = minimize_scalar(lambda p: c.plan(p, target, balance)[0], bounds=(p_lo, p_hi), method="bounded",
                           options={"xatol": 1e-6})
    return grid, costs, best


@pytest.mark.parametrize("vehicle, where, factor, balance", [
    ("vt642", 0, 1.1, False), ("vt642", 6, 1.1, False), ("vt642", 2, 1.1, False), ("vt642", 14, 1.25, False),
    ("simple-regen", 0, 1.1, False), ("simple-regen", 14, 1.1, False), ("simple-regen", 9, 1.25, False),
    ("hybrid", "short", 1.2, True), ("hybrid", 6, 1.1, True), ("hybrid", 2, 1.1, True),
])
def test_optimise_section_finds_the_brute_force_minimum(vehicle, where, factor, balance):
    """The optimised cost is that of its p_va's exact plan (time met, SOC balanced) to the slack of
    meeting the time to t_tol and the balance to soc_tol (``Case.cost_slack``), and that exact plan
    is not worse than the grid's minimum nor scipy's, to |dcost/dp| p_tol (the golden section's
    final bracket; the slope from the grid around the result) plus twice the slack (below)."""
    c = case(vehicle, where)
    target = factor * c.fastest_time()
    r = optimise_section(c.veh, c.sec, c.length, 1.0, target, c.soc0, balance, c.lim)
    assert r.status == SEARCH_OK and r.iterations > 0
    assert abs(r.time_s - target) <= S.time_tol_s
    if balance:
        assert abs(r.soc_end - c.soc0) <= S.soc_tol
    # the record is the run of its plan, bit for bit
    rr = c.run(r.p_va, r.s_cr_m, 1.0, r.x)
    assert (rr.time_s, rr.cost, rr.soc_end) == (r.time_s, r.cost, r.soc_end)

    grid, costs, best = brute_force_optimum(vehicle, where, factor, balance)
    assert np.isfinite(costs).all() and best.success
    exact, s_cr, x = c.plan(r.p_va, target, balance)
    slack = c.cost_slack(r.p_va, s_cr, x, balance)
    assert abs(r.cost - exact) <= slack + ROUNDING * exact
    # fuel_at is the evaluation the golden section minimises; at the same p_va over the whole s_cr
    # (and x) range it finds another root (the search's brackets come from its neighbours), both
    # within the slack of the exact plan
    e = fuel_at(c.veh, c.sec, c.length, r.p_va, 1.0, target, c.soc0, balance, c.lim)
    assert abs(e.cost - exact) <= slack + ROUNDING * exact
    oracle = min(costs.min(), best.fun)
    bracket = SLOPE_MARGIN * grid_slope(grid, costs, r.p_va) * S.p_tol
    # the golden section compares evaluations that are each off by up to the slack: it cannot rank two
    # p_va whose exact costs differ by less than twice that (e.g. simple-regen-9: its plan is 147 J
    # = 1.4e-5 above the oracles', with bracket 128 J and slack 188 J)
    assert exact <= oracle + bracket + 2 * slack + ROUNDING * exact, (exact, oracle, bracket, slack)


@pytest.mark.parametrize("vehicle, where, factor, balance", [("vt642", 1, 0.97, False),
                                                             ("hybrid", "short", 0.97, True)])
def test_optimise_section_infeasible(vehicle, where, factor, balance):
    c = case(vehicle, where)
    target = factor * c.fastest_time()
    assert c.no_coast_time(1.0) > target  # not even the fastest run makes it
    r = optimise_section(c.veh, c.sec, c.length, 1.0, target, c.soc0, balance, c.lim)
    assert r.status == SEARCH_INFEASIBLE


# ---------------------------------------------------------------------------------------------
# balance_soc: the boosting factor x with SOC_end = SOC_start

SOC_MIN, SOC_MAX = HYBRID.battery.soc_min, HYBRID.battery.soc_max


@pytest.mark.parametrize("where, p_va, share, soc0", [
    (0, 1.0, None, None), (12, 0.7, None, 0.5), (2, 0.8, 0.5, None), ("short", 0.9, 0.3, 0.6),
])
def test_balance_soc_is_the_root(where, p_va, share, soc0):
    """|SOC_end - SOC_start| <= soc_tol at the x found, and x within soc_tol / |dSOC_end/dx| of
    brentq's root (x_tol = 1e-9 is far tighter: the SOC test stops the search)."""
    c = case("hybrid", where, soc0)
    s_cr = NO_COAST if share is None else share * c.length
    b = balance_soc(c.veh, c.sec, c.length, p_va, s_cr, 1.0, c.soc0, c.lim)
    assert b.status == SEARCH_OK and -1.0 < b.x < 1.0
    assert abs(b.soc_end - c.soc0) <= S.soc_tol
    r = c.run(p_va, s_cr, 1.0, b.x)
    assert (b.soc_end, b.cost, b.time_s) == (r.soc_end, r.cost, r.time_s)
    root = c.balanced_x(p_va, s_cr)
    assert abs(c.run(p_va, s_cr, 1.0, root).soc_end - c.soc0) <= 1e-9  # SOC_end continuous in x here
    slope = c.soc_slope(p_va, s_cr, root)
    assert slope < 0.0  # boosting more empties the battery
    assert abs(b.x - root) <= SLOPE_MARGIN * S.soc_tol / abs(slope) + c.lim.x_tol


@pytest.mark.parametrize("where, p_va, soc0, status, x_end", [
    (6, 0.8, SOC_MIN, SEARCH_OK, None), (6, 0.8, SOC_MAX, SEARCH_SOC_LOW, -1.0),
    (0, 1.0, SOC_MAX, SEARCH_SOC_LOW, -1.0),
])
def test_balance_soc_beyond_the_split(where, p_va, soc0, status, x_end):
    """At the SOC floor recuperation alone lifts the SOC: no split x in [-1, 1] brings it back, and
    x in (1, 2] recuperates only the share 2 - x (the friction brake takes the rest), which balances it
    (issue 18). At the ceiling the electrical auxiliaries lower it, and no charging restores it
    (SOC_LOW). The scan over x says the same: every x in [-1, 1] misses the balance on the one side."""
    c = case("hybrid", where, soc0)
    excess = np.array([c.run(p_va, NO_COAST, 1.0, x).soc_end - soc0 for x in np.linspace(-1.0, 1.0, 21)])
    b = balance_soc(c.veh, c.sec, c.length, p_va, NO_COAST, 1.0, soc0, c.lim)
    if status == SEARCH_OK:
        assert (excess > S.soc_tol).all()
        assert b.status == SEARCH_OK and 1.0 < b.x <= 2.0 and abs(b.soc_end - soc0) <= S.soc_tol
        # SOC_end falls (weakly) as x grows in (1, 2], so the balanced x form one interval: brentq's
        # root lies in it, and the search's x is in it too (SOC_end may be flat there: no slope test)
        scan = [c.run(p_va, NO_COAST, 1.0, x).soc_end for x in np.linspace(1.0, 2.0, 41)]
        assert all(a >= b_ - 1e-12 for a, b_ in zip(scan, scan[1:]))
        root = brentq(lambda x: c.run(p_va, NO_COAST, 1.0, x).soc_end - soc0, 1.0, 2.0, xtol=1e-12)
        assert abs(c.run(p_va, NO_COAST, 1.0, root).soc_end - soc0) <= S.soc_tol
    else:
        assert (excess < -S.soc_tol).all()
        assert (b.status, b.x) == (status, x_end)


# ---------------------------------------------------------------------------------------------
# optimise_braking (Hybrid 2): the braking-force factor q around the balanced p_va search


def balanced_optimum(c, q, target):
    """Hybrid 1 at braking factor q (``optimise_section``, p_va up to 1): its cost, inf where it fails."""
    r = optimise_section(c.veh, c.sec, c.length, q, target, c.soc0, True, c.lim)
    return r.cost if r.status == SEARCH_OK else math.inf


# Hybrid 1's cost is not unimodal in q: it is a sawtooth. The step loop's recuperated energy jumps
# where s_cr crosses certain points while the time stays continuous, so the time- and SOC-exact
# plan's cost drops by up to ~3 % at some q and rises between them (vt642-hybrid on SHORT at 1.2 x
# the fastest time, scanned in steps of 0.01: 0.4709 kg at q = 0.72, 0.4580 kg at q = 0.73, rising
# again to 0.4769 kg at q = 0.99, and the lowest, 0.4578 kg, at q = 1). A golden section on q
# therefore ends in one tooth, not necessarily the lowest. So the test holds the search to what a
# bracketing search can promise on such a function: never worse than Hybrid 1 (q = 1 is a
# candidate), and not beaten by its neighbours q +- k q_tol (a local minimum of the scanned
# function, or the low side of a jump). The target is 1.25 x the fastest time, where softer braking
# pays (the search: q = 0.81, 2.8 % below Hybrid 1; at 1.2 x, with the FBS calibration's auxiliary
# load, q = 1 is the scan's minimum, so the interior case is not exercised there).


def test_optimise_braking_is_a_local_minimum_and_not_worse_than_hybrid_1():
    c = case("hybrid", "short")
    target = 1.25 * c.fastest_time()
    b = optimise_braking(c.veh, c.sec, c.length, target, c.soc0, c.lim)
    assert b.status == SEARCH_OK and S.p_floor <= b.q < 1.0  # softer braking pays here
    assert abs(b.time_s - target) <= S.time_tol_s and abs(b.soc_end - c.soc0) <= S.soc_tol
    assert b.cost == balanced_optimum(c, b.q, target)  # the plan is Hybrid 1's at that q
    assert b.cost <= balanced_optimum(c, 1.0, target)  # q = 1 is a candidate: never worse than Hybrid 1
    # the neighbours: none is cheaper by more than |dcost/dq| q_tol (the result lies within the final
    # bracket, q_tol wide, of the local minimum; the slope from the nearest neighbours) plus the
    # inner searches' errors, each the slack of meeting time and SOC (at the result: 1.2e-4 kg)
    _, s_cr, x = c.plan(b.p_va, target, True, b.q)
    slack = c.cost_slack(b.p_va, s_cr, x, True, b.q)
    ks = np.array([-3, -2, -1, 1, 2, 3])
    costs = np.array([balanced_optimum(c, b.q + k * S.q_tol, target) for k in ks])
    slope = max(abs(costs[2] - b.cost), abs(costs[3] - b.cost)) / S.q_tol
    allowed = SLOPE_MARGIN * slope * S.q_tol + 2 * slack
    assert (costs >= b.cost - allowed).all(), (costs - b.cost, allowed)


@pytest.mark.parametrize("factor", [1.25, 1.1, 0.97])
def test_optimise_braking_without_the_fallbacks_is_the_same_search(factor):
    """``fallback=None`` (the paper's search alone at every q: what ``solve.sections`` calls first, so
    that a line that never needs the fallbacks never compiles them) returns the default's result, bit
    for bit, where no q needs a fallback -- here softer braking, full braking and infeasible."""
    c = case("hybrid", "short")
    target = factor * c.fastest_time()
    full = optimise_braking(c.veh, c.sec, c.length, target, c.soc0, c.lim)
    alone = optimise_braking(c.veh, c.sec, c.length, target, c.soc0, c.lim, -1.0, None)
    assert full.status != SEARCH_NO_CANDIDATE
    assert alone == full


# a 3 % descent over 7 km below a 100 km/h limit: at soft braking (q <= 0.7, 10 % reserve) the paper's
# search meets the time with no candidate (found by a scan of descents, limits and q)
DESCENT = fastrail.Track(stations_m=[0.0, 8000.0], speed_limits=[(0.0, 8000.0, 100 * KMH)],
                         gradients=[(0.0, 500.0, 0.0), (500.0, 7500.0, -0.03), (7500.0, 8000.0, 0.0)],
                         return_journey=False)


def test_optimise_braking_runs_again_with_the_fallbacks_where_a_q_needs_them():
    c = Case(HYBRID, DESCENT.sections[0], HYBRID.battery.soc_start)
    target = 1.1 * c.fastest_time()
    alone = optimise_braking(c.veh, c.sec, c.length, target, c.soc0, c.lim, -1.0, None)
    assert alone.status == SEARCH_NO_CANDIDATE and math.isinf(alone.cost)
    full = optimise_braking(c.veh, c.sec, c.length, target, c.soc0, c.lim)
    assert full.status == SEARCH_OK
    # the journey API takes the second call's result: the same plan, and it meets the time
    sec = fastrail.optimise(HYBRID, DESCENT, running_times_s=[target], optimise_braking=True, n_jobs=1, method="paper").sections[0]
    assert (sec.q, sec.p_va, sec.s_cr_m, sec.x) == (full.q, full.p_va, full.s_cr_m, full.x)
    assert abs(sec.time_s - target) <= S.time_tol_s


def test_optimise_braking_infeasible():
    c = case("hybrid", "short")
    target = 0.97 * c.fastest_time()
    b = optimise_braking(c.veh, c.sec, c.length, target, c.soc0, c.lim)
    assert b.status == SEARCH_INFEASIBLE and math.isinf(b.cost)
