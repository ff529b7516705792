"""Warm times of the other compiled families side by side with another checkout: the eco method and the
braking-curve method on the diesel Table I journey, and the DP reference of one subsection.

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
cases = {
    "eco_journey": lambda: fastrail.optimise(v, t, reserve=0.1, n_jobs=1, method="eco").fuel_l,
    "curve_journey": lambda: fastrail.optimise(v, t, reserve=0.1, n_jobs=1, braking="curve").fuel_l,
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
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(summary, fh, indent=1)


if __name__ == "__main__":
    main()
