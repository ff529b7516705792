"""Warm times of the compiled families side by side with another checkout: the paper method, the eco method
and the braking-curve method on the diesel Table I journey, the paper and eco methods on Hybrid 1, and the
DP reference of one subsection; and per checkout the eco family's time over the paper method's.

    python bench/bench_methods.py --ref /path/to/other/checkout [--rounds 5] [--repeat 3]

Each round runs both checkouts in turn in fresh processes (after a warm-up that compiles or loads the
kernels); per process the least of ``--repeat`` runs; reported: the least per checkout over the rounds
and the median of the ratios new / ref round by round, with each checkout's fuel totals (they must agree).
"""

import json
import statistics

from bench_interface import checkout_parser, run_in_checkout

_WARM = r"""
import json, time
import fastrail
from fastrail.studies.optimal_reference import minimum_running_time_s
v, t = fastrail.load_vehicle("vt642"), fastrail.load_track("maintalbahn")
h = fastrail.load_vehicle("vt642-hybrid")
cases = {
    "paper_journey": lambda: fastrail.optimise(v, t, reserve=0.1, n_jobs=1, method="paper").fuel_l,
    "eco_journey": lambda: fastrail.optimise(v, t, reserve=0.1, n_jobs=1, method="eco").fuel_l,
    "curve_journey": lambda: fastrail.optimise(v, t, reserve=0.1, n_jobs=1, braking="curve", method="paper").fuel_l,
    "paper_hybrid_journey": lambda: fastrail.optimise(h, t, reserve=0.1, n_jobs=1, method="paper").fuel_l,
    "eco_hybrid_journey": lambda: fastrail.optimise(h, t, reserve=0.1, n_jobs=1, method="eco").fuel_l,
    "dp_subsection": lambda: fastrail.optimal_reference(v, t, 1, 1.1 * minimum_running_time_s(v, t, 1),
                                                        refine=False).cost,
}
out = {}
for k, f in cases.items():
    total = f()
    best = min(_time(f) for _ in range(REPEAT))
    out[k] = [best, total]
print(json.dumps(out))
"""

_TIMER = """
def _time(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0
"""


def main(argv=None):
    ap = checkout_parser(__doc__)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    code = _WARM.replace("out = {}", _TIMER + "\nout = {}").replace("REPEAT", str(args.repeat))
    rounds = []
    for i in range(args.rounds):
        ref, new = run_in_checkout(args.ref, code), run_in_checkout(args.new, code)
        rounds.append((ref, new))
        print(f"  round {i + 1}: " + "; ".join(f"{k} ref {ref[k][0]:.3f} s new {new[k][0]:.3f} s" for k in ref))
    summary = {}
    for k in rounds[0][0]:
        ratios = [n[k][0] / r[k][0] for r, n in rounds]
        summary[k] = {"ref_least_s": min(r[k][0] for r, _ in rounds), "new_least_s": min(n[k][0] for _, n in rounds),
                      "ratio_median": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios),
                      "ref_total": rounds[0][0][k][1], "new_total": rounds[0][1][k][1]}
        s = summary[k]
        print(f"{k:16} ref {s['ref_least_s']:.3f} s  new {s['new_least_s']:.3f} s  ratio {s['ratio_median']:.3f} "
              f"({s['ratio_min']:.3f}-{s['ratio_max']:.3f})  totals {s['ref_total']!r} / {s['new_total']!r}")
    for prefix in ("", "hybrid_"):
        eco, paper = f"eco_{prefix}journey", f"paper_{prefix}journey"
        if eco in summary and paper in summary:
            # eco / paper within one checkout, round by round (the "at most 3x the paper method")
            for side, at in (("ref", 0), ("new", 1)):
                per = [pair[at][eco][0] / pair[at][paper][0] for pair in rounds]
                summary[f"eco_over_paper_{prefix}{side}"] = statistics.median(per)
                print(f"eco / paper {prefix or 'diesel_'}journey, {side}: {statistics.median(per):.2f} "
                      f"({min(per):.2f}-{max(per):.2f})")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(summary, fh, indent=1)


if __name__ == "__main__":
    main()
