"""Warm journeys on 1 and 2 workers, in fresh processes, side by side with another checkout.

    python bench/bench_workers.py [--ref /path/to/other/checkout] [--pairs 7] [--json F]

Each process loads the kernels (JIT cache present), runs each journey once to warm up, then times
the median of several runs: the diesel's Table I (fuel-optimised, +10 %) and Hybrid 1, each with
``n_jobs`` 1 and 2. With ``--ref`` the two checkouts run in turn, A B A B, and the ratio of every
figure is taken pair by pair (this machine is noisy: quote the medians of the ratios).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent

_CHILD = r"""
import json, statistics, time
import fastrail
track = fastrail.load_track("maintalbahn")
out = {}
for name, vehicle, repeat in (("diesel", "vt642", 15), ("hybrid-1", "vt642-hybrid", 7)):
    veh = fastrail.load_vehicle(vehicle)
    for n_jobs in (1, 2):
        fastrail.optimise(veh, track, reserve=0.10, n_jobs=n_jobs, method="paper")
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            fastrail.optimise(veh, track, reserve=0.10, n_jobs=n_jobs, method="paper")
            times.append(time.perf_counter() - t0)
        out[f"{name}, {n_jobs} worker(s), ms"] = 1000 * statistics.median(times)
print(json.dumps(out))
"""


def figures(tree):
    env = dict(os.environ, PYTHONPATH=str(Path(tree) / "src"))
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", help="another checkout, run in turn with this one")
    ap.add_argument("--new", default=str(HERE), help="this checkout (default: the one holding this script)")
    ap.add_argument("--pairs", type=int, default=7)
    ap.add_argument("--json", help="also write every run's figures to this JSON file")
    args = ap.parse_args(argv)
    runs = {"new": [], "ref": []}
    for _ in range(args.pairs):
        runs["new"].append(figures(args.new))
        if args.ref:
            runs["ref"].append(figures(args.ref))
    for key in runs["new"][0]:
        new = statistics.median(r[key] for r in runs["new"])
        line = f"{key:<28} new {new:7.1f}"
        if args.ref:
            ref = statistics.median(r[key] for r in runs["ref"])
            ratios = [a[key] / b[key] for a, b in zip(runs["new"], runs["ref"])]
            line += f"   ref {ref:7.1f}   ratio median {statistics.median(ratios):.2f} (pairs " \
                    f"{', '.join(f'{r:.2f}' for r in ratios)})"
        print(line)
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1))


if __name__ == "__main__":
    main()
