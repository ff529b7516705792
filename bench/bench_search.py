"""Searches that reuse work (issue 15): warm journey times of this checkout against another one, and
the steps the cruise-end bisection simulates with and without its shared prefix.

    python bench/bench_search.py --ref /path/to/other/checkout [--rounds 5] [--repeat 5]

* journeys: ``optimise`` of the Maintalbahn (10 % reserve, 1 worker) for the diesel VT642 and Hybrid 1,
  the least of ``--repeat`` runs after a warm-up per process; the two checkouts in turn in fresh
  processes (A B A B ...), ``--rounds`` times; reported: the least per checkout over the rounds
  (other processes on a shared machine only ever add time) and the median of the ratios new / ref
  round by round. The two checkouts' totals are printed too: the search must find the same plans.
* steps (this checkout only): for every subsection of the diesel journey, at the p_va the search chose,
  the cruise-end bisection of ``kernels.search.solve_cruise_end`` replayed in Python, once with
  every run from departure and once restarting from the state at the lower bracket end (what the
  compiled search does): the simulated steps of both and their ratio, with a check that both
  replays find the same cruise end.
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
    out[name] = {"s": best, "time_s": float(j.time_s), "fuel_l": float(j.fuel_l)}
print(json.dumps(out))
"""


def bisection_steps():
    """Simulated steps of the cruise-end bisection at each subsection's chosen p_va, from departure
    and restarted from the lower end's state (a replay of ``solve_cruise_end``'s loop)."""
    import numpy as np

    import fastrail
    from fastrail.kernels.pack import max_steps_for, pack_limits, pack_vehicle
    from fastrail.kernels.pack_braking import packed_section
    from fastrail.kernels.section import ST_K, STATE_SIZE, run, run_from
    from fastrail.solve.inputs import SearchSettings

    track = fastrail.load_track("maintalbahn")
    vehicle = fastrail.load_vehicle("vt642").on_line(track.max_limit_m_s)
    journey = fastrail.optimise(vehicle, track, reserve=0.10, n_jobs=1)
    veh = pack_vehicle(vehicle)
    total_full = total_reused = 0
    for sec, row in zip(track.sections, journey.sections):
        psec, n = packed_section(sec, vehicle, "paper", 1.0), max_steps_for(sec)
        lim = pack_limits(SearchSettings(), n)
        length, p, target = sec.length_m, row.p_va, row.target_time_s
        found = []
        for reuse in (False, True):
            at_lo, trial = np.zeros((1, STATE_SIZE)), np.zeros((1, STATE_SIZE))
            steps = 0

            def go(s_cr):
                nonlocal steps
                if not reuse:
                    r = run(veh, psec, length, p, s_cr, 1.0, 0.0, 0.5, n)
                    steps += r.steps
                    return r
                start_k = int(at_lo[0, ST_K]) if at_lo[0, 0] == 1.0 else 0
                r = run_from(veh, psec, length, p, s_cr, 1.0, 0.0, 0.5, n, at_lo, trial)
                steps += r.steps - start_k
                return r

            r = run(veh, psec, length, p, length, 1.0, 0.0, 0.5, n)
            steps += r.steps
            r = go(0.0)
            if reuse:
                at_lo, trial = trial, at_lo
            lo, hi, best = 0.0, length, (0.0, r.time_s)
            for _ in range(lim.max_iter):
                mid = 0.5 * (lo + hi)
                r = go(mid)
                if abs(r.time_s - target) < abs(best[1] - target):
                    best = (mid, r.time_s)
                if abs(r.time_s - target) <= lim.t_tol:
                    break
                if r.time_s > target:
                    lo = mid
                    if reuse:
                        at_lo, trial = trial, at_lo
                else:
                    hi = mid
                if hi - lo <= lim.s_cr_tol_m:
                    break
            found.append((best, steps))
        assert found[0][0] == found[1][0], "the restarted bisection found another cruise end"
        total_full += found[0][1]
        total_reused += found[1][1]
    return {"steps_from_departure": total_full, "steps_restarted": total_reused,
            "ratio": total_full / total_reused}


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
                  "new_totals": [rounds[0][1][k]["time_s"], rounds[0][1][k]["fuel_l"]]}
    res["bisection_steps"] = bisection_steps()
    print(json.dumps(res, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
