"""Searches that reuse work (issue 15): warm journey times of this checkout against another one, and
the steps one optimised subsection simulates in the searches' three forms.

    python bench/bench_search.py --ref /path/to/other/checkout [--rounds 5] [--repeat 5]

* journeys: ``optimise`` of the Maintalbahn (10 % reserve, 1 worker) for the diesel VT642 and Hybrid 1,
  the least of ``--repeat`` runs after a warm-up per process; the two checkouts in turn in fresh
  processes (A B A B ...), ``--rounds`` times; reported: the least per checkout over the rounds
  (other processes on a shared machine only ever add time) and the median of the ratios new / ref
  round by round, and the runs (``simulations``) the journey's searches made. The two checkouts'
  totals are printed too: the searches must find plans of the same fuel to their tolerances.
* steps (this checkout only): every diesel subsection's optimisation (the p_va range, the golden
  section, its cruise-end searches) replayed in Python on the compiled runs (``_Replay``) in three
  forms -- every run from departure and every cruise end bisected on [0, length] (before issue 15),
  with restarts from the slow end's state (9eae334), and with each cruise end searched between its
  neighbours' (this checkout) -- the simulated steps per subsection and their ratios; the last
  replay must find the compiled search's plan bit for bit.
"""

import json
import statistics
from pathlib import Path

from bench_interface import checkout_parser, run_in_checkout

_JOURNEYS = r"""
import json, time
import fastrail
track = fastrail.load_track("maintalbahn")
out = {}
for name in ("vt642", "vt642-hybrid"):
    v = fastrail.load_vehicle(name)
    j = fastrail.optimise(v, track, reserve=0.10, n_jobs=1)  # warm-up: cache load, first calls
    best = float("inf")
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        j = fastrail.optimise(v, track, reserve=0.10, n_jobs=1)
        best = min(best, time.perf_counter() - t0)
    out[name] = {"s": best, "time_s": float(j.time_s), "fuel_l": float(j.fuel_l),
                 "simulations": sum(int(s.simulations) for s in j.sections)}
print(json.dumps(out))
"""


class _Replay:
    """``kernels.search.optimise_section_paper`` of the diesel replayed in Python on the compiled runs,
    counting the simulated steps, in three forms:

    * ``"departure"``: every run from departure, every cruise end bisected on [0, length], the bracket
      ends evaluated again (the search before issue 15);
    * ``"restart"``: the same, each bisection run going on from the slow end's saved state (9eae334);
    * ``"between"``: restarts, each point's cruise end searched between its neighbours' and the ends
      taken from the search where it had them (this checkout's ``solve_cruise_end_within``).

    The replay must find what the compiled search finds (checked by the caller): the figures are then
    those of the compiled code."""

    def __init__(self, veh, sec, length, target, lim, mode):
        import numpy as np

        from fastrail.kernels.section import ST_K, STATE_SIZE, run_from

        self.np, self.ST_K, self.STATE_SIZE, self.run_from = np, ST_K, STATE_SIZE, run_from
        self.veh, self.sec, self.length, self.target, self.lim, self.mode = veh, sec, length, target, lim, mode
        self.steps = 0

    def _state(self):
        return self.np.zeros((1, self.STATE_SIZE))

    def run(self, p, s_cr, start=None, keep=None):
        start = self._state() if start is None or self.mode == "departure" else start
        keep = self._state() if keep is None else keep
        k0 = int(start[0, self.ST_K]) if start[0, 0] == 1.0 else 0
        r = self.run_from(self.veh, self.sec, self.length, p, s_cr, 1.0, 0.0, 0.5, self.lim.max_steps, start, keep)
        self.steps += r.steps - k0
        return r

    def p_range(self):
        lim, tgt = self.lim, self.target

        def bisect(lo, hi, coast):
            while hi - lo > lim.p_tol:
                mid = 0.5 * (lo + hi)
                if self.run(mid, 0.0 if coast else self.length).time_s > tgt:
                    lo = mid
                else:
                    hi = mid
            return lo if coast else hi

        self.run(lim.p_ceil, self.length)
        t_floor = self.run(lim.p_floor, self.length).time_s
        p_min = lim.p_floor if t_floor <= tgt else bisect(lim.p_floor, lim.p_ceil, False)
        t_c = self.run(lim.p_ceil, 0.0).time_s
        p_max = lim.p_ceil if t_c >= tgt else max(bisect(p_min, lim.p_ceil, True), p_min)
        return p_min, p_max

    def _bisect(self, p, lo, hi, t_lo, cost_lo, at_lo, trial):
        """(s_cr, cost) of the bisection on [lo, hi], or None where it does not meet the time."""
        tgt, tol = self.target, self.lim.t_tol
        best = (lo, t_lo, cost_lo)
        for _ in range(self.lim.max_iter):
            mid = 0.5 * (lo + hi)
            r = self.run(p, mid, at_lo, trial)
            if abs(r.time_s - tgt) < abs(best[1] - tgt):
                best = (mid, r.time_s, r.cost)
            if abs(r.time_s - tgt) <= tol:
                break
            if r.time_s > tgt:
                lo, (at_lo, trial) = mid, (trial, at_lo)
            else:
                hi = mid
            if hi - lo <= self.lim.s_cr_tol_m:
                break
        return (best[0], best[2]) if abs(best[1] - tgt) <= tol else None

    def cruise_end(self, p, lo_b=0.0, hi_b=None):
        """(s_cr, cost) or None: solve_cruise_end, or solve_cruise_end_within on [lo_b, hi_b]."""
        tgt, tol, length = self.target, self.lim.t_tol, self.length
        if self.mode == "between" and hi_b is not None and (lo_b > 0.0 or hi_b < length):
            at_lo, trial = self._state(), self._state()
            r = self.run(p, lo_b, trial, at_lo)
            if abs(r.time_s - tgt) <= tol:
                return lo_b, r.cost
            if r.time_s > tgt and hi_b > lo_b:
                t_lo, cost_lo = r.time_s, r.cost
                r = self.run(p, hi_b, at_lo, trial)
                if abs(r.time_s - tgt) <= tol:
                    return hi_b, r.cost
                if r.time_s < tgt:
                    found = self._bisect(p, lo_b, hi_b, t_lo, cost_lo, at_lo, trial)
                    if found is not None:
                        return found
        r = self.run(p, length)
        if r.time_s > tgt + tol:
            return None
        if r.time_s >= tgt - tol:
            return length, r.cost
        at_lo, trial = self._state(), self._state()
        r = self.run(p, 0.0, trial, at_lo)
        if r.time_s < tgt - tol:
            return None
        return self._bisect(p, 0.0, length, r.time_s, r.cost, at_lo, trial)

    def optimise(self):
        """(p_va, s_cr, cost) of the golden section on p_va."""
        import math

        from fastrail.kernels.search import INV_PHI

        between = self.mode == "between"

        def ev(p, left, right):  # left / right: the neighbours' (s_cr, cost), None where not known
            hi_b = left[0] if between and left is not None and math.isfinite(left[1]) else self.length
            lo_b = right[0] if between and right is not None and math.isfinite(right[1]) else 0.0
            ce = self.cruise_end(p, lo_b, hi_b)
            return (ce[0], ce[1]) if ce is not None else (math.nan, math.inf)

        a, b = self.p_range()
        ea = eb = None
        c, d = b - INV_PHI * (b - a), a + INV_PHI * (b - a)
        ec = ev(c, ea, eb)
        ed = ev(d, ec, eb)
        while b - a > self.lim.p_tol:
            if ec[1] <= ed[1]:
                b, eb, d, ed = d, ed, c, ec
                c = b - INV_PHI * (b - a)
                ec = ev(c, ea, ed)
            else:
                a, ea, c, ec = c, ec, d, ed
                d = a + INV_PHI * (b - a)
                ed = ev(d, ec, eb)
        p, best = (c, ec) if ec[1] <= ed[1] else (d, ed)
        if ea is None or not between:
            ea = ev(a, None, ec)
        if ea[1] < best[1]:
            p, best = a, ea
        if eb is None or not between:
            eb = ev(b, ed, None)
        if eb[1] < best[1]:
            p, best = b, eb
        return p, best[0], best[1]


def subsection_steps():
    """Simulated steps of every diesel subsection's optimisation (the p_va range, the golden section
    and its cruise-end searches) in the three forms of :class:`_Replay`, the last checked against the
    compiled search bit for bit."""
    import fastrail
    from fastrail.kernels.pack import max_steps_for, pack_limits, pack_vehicle
    from fastrail.kernels.pack_braking import packed_section
    from fastrail.kernels.search import optimise_section_paper
    from fastrail.solve.inputs import SearchSettings

    track = fastrail.load_track("maintalbahn")
    vehicle = fastrail.load_vehicle("vt642").on_line(track.max_limit_m_s)
    journey = fastrail.optimise(vehicle, track, reserve=0.10, n_jobs=1, method="paper")
    veh = pack_vehicle(vehicle)
    totals = {"departure": 0, "restart": 0, "between": 0}
    for sec, row in zip(track.sections, journey.sections):
        psec = packed_section(sec, vehicle, "paper", 1.0)
        lim = pack_limits(SearchSettings(method="paper"), max_steps_for(sec))
        found = {}
        for mode in totals:
            rp = _Replay(veh, psec, sec.length_m, row.target_time_s, lim, mode)
            found[mode] = rp.optimise()
            totals[mode] += rp.steps
        r = optimise_section_paper(veh, psec, sec.length_m, 1.0, row.target_time_s, 0.5, False, lim)
        assert found["between"] == (r.p_va, r.s_cr_m, r.cost), "the replay is not the compiled search"
        assert found["departure"] == found["restart"], "the restarted search found another plan"
    n = len(track.sections)
    return {"subsections": n, **{f"steps_per_subsection_{k}": v / n for k, v in totals.items()},
            "ratio_departure_to_between": totals["departure"] / totals["between"],
            "ratio_restart_to_between": totals["restart"] / totals["between"]}


def main(argv=None):
    ap = checkout_parser(__doc__)
    ap.add_argument("--rounds", type=int, default=5, help="A B rounds (default 5)")
    ap.add_argument("--repeat", type=int, default=5, help="timed journeys per process and vehicle (default 5)")
    args = ap.parse_args(argv)
    code = _JOURNEYS.replace("REPEAT", str(args.repeat))
    rounds = []
    for i in range(args.rounds):
        a, b = run_in_checkout(args.ref, code), run_in_checkout(args.new, code)
        rounds.append((a, b))
        print(f"  round {i + 1}: " + "; ".join(f"{k} ref {a[k]['s']:.3f} s new {b[k]['s']:.3f} s" for k in a),
              flush=True)
    res = {"ref": args.ref, "new": args.new, "rounds": args.rounds}
    for k in rounds[0][0]:
        ratios = [b[k]["s"] / a[k]["s"] for a, b in rounds]
        res[k] = {"ref_least_s": min(a[k]["s"] for a, _ in rounds), "new_least_s": min(b[k]["s"] for _, b in rounds),
                  "ratio_median": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios),
                  "ref_totals": [rounds[0][0][k]["time_s"], rounds[0][0][k]["fuel_l"]],
                  "new_totals": [rounds[0][1][k]["time_s"], rounds[0][1][k]["fuel_l"]],
                  "ref_simulations": rounds[0][0][k]["simulations"], "new_simulations": rounds[0][1][k]["simulations"]}
    res["subsection_steps"] = subsection_steps()
    print(json.dumps(res, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
