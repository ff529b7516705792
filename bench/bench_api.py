"""Library-call overhead, side by side with another checkout: what a user pays per ``evaluate_section``
and ``time_optimal`` call beyond the compiled run.

    python bench/bench_api.py [--ref /path/to/other/checkout] [--pairs 3]

In fresh processes, the checkouts in turn (A B A B ...), after a warm-up call (compile time never
enters a figure), medians of 7 batches:

* ``evaluate_section`` per call (subsection 3 of the Maintalbahn, VT642, p_va = 0.8, no coasting) [us];
* the compiled work of that run: ``kernels.section.run`` (no record) called directly [us];
* API call overhead = the two's difference [us];
* simulated seconds per wall second through ``evaluate_section``;
* ``time_optimal`` of the whole Maintalbahn journey (26 recorded runs) [ms];
* the process's first ``optimise`` (Table I, 2 workers: kernels loaded from the JIT cache, workers
  started) [s], and warm ``optimise`` on 1 and 2 workers, medians of 5 [ms].
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent

_CODE = r"""
import json, statistics, time
import fastrail
from fastrail.kernels.section import NO_COAST, run
try:
    from fastrail.kernels.pack import max_steps_for, pack_section, pack_vehicle
except ImportError:  # checkouts before the package layout
    from fastrail.packing import max_steps_for, pack_section, pack_vehicle
v = fastrail.load_vehicle("vt642")
t = fastrail.load_track("maintalbahn")
t0 = time.perf_counter()
fastrail.optimise(v, t, reserve=0.1, n_jobs=2, method="paper")
first_optimise_s = time.perf_counter() - t0
sec = t.sections[3]
veh, psec, n = pack_vehicle(v), pack_section(sec), max_steps_for(sec)


def median_us(fn, calls):
    fn()
    out = []
    for _ in range(7):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        out.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(out)


api = median_us(lambda: fastrail.evaluate_section(v, t, 3, 0.8, method="paper"), 300)
kernel = median_us(lambda: run(veh, psec, sec.length_m, 0.8, NO_COAST, 1.0, 0.0, 0.5, n), 300)
sim_s = fastrail.evaluate_section(v, t, 3, 0.8, method="paper").time_s
journey = median_us(lambda: fastrail.time_optimal(v, t, method="paper"), 5) / 1e3
warm = {n: median_us(lambda: fastrail.optimise(v, t, reserve=0.1, n_jobs=n, method="paper"), 5) / 1e3 for n in (1, 2)}
print(json.dumps({"evaluate_section_us": api, "compiled_run_us": kernel, "overhead_us": api - kernel,
                  "sim_s_per_wall_s": sim_s / (api * 1e-6), "time_optimal_ms": journey,
                  "first_optimise_2_jobs_s": first_optimise_s, "optimise_1_job_warm_ms": warm[1],
                  "optimise_2_jobs_warm_ms": warm[2]}))
"""


def measure(tree):
    env = dict(os.environ, PYTHONPATH=str(Path(tree) / "src"))
    out = subprocess.run([sys.executable, "-c", _CODE], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", help="another checkout (a directory holding src/fastrail) measured in turn")
    ap.add_argument("--pairs", type=int, default=3)
    args = ap.parse_args()
    trees = {"this": HERE} | ({"ref": Path(args.ref)} if args.ref else {})
    runs = {k: [] for k in trees}
    for _ in range(args.pairs):
        for k, tree in trees.items():
            runs[k].append(measure(tree))
    keys = list(runs["this"][0])
    print(f"{'figure':<22}" + "".join(f"{k:>14}" for k in trees) + ("   ratio this/ref" if args.ref else ""))
    for key in keys:
        med = {k: statistics.median(r[key] for r in runs[k]) for k in trees}
        line = f"{key:<22}" + "".join(f"{med[k]:14.1f}" for k in trees)
        if args.ref:
            ratios = [a[key] / b[key] for a, b in zip(runs["this"], runs["ref"])]
            line += f"   {statistics.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f})"
        print(line)


if __name__ == "__main__":
    main()
