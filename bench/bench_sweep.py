"""Sweep throughput: diesel and hybrid journeys per second, 1 vs 2 workers, memory vs sweep length.

    python bench/bench_sweep.py [--json bench/results/sweep.json] [--quick]

Each case is a whole Table-I journey on the Maintalbahn (time-optimal + 26 fuel-optimised
subsections). A warm-up sweep first, so worker start-up and JIT-cache loading stay out of the
rates (they are reported once, as the warm-up's wall time). End to end: 40 cases in a fresh
interpreter, on the default backend (threads) and on loky processes, against 40 x the warm
per-journey time. Memory: peak RSS of a fresh process running 100 and 1000 cases (flat memory
means rows go to the store, not to RAM).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import fastrail


def _grid(n):
    reserves = np.linspace(0.02, 0.30, 10).tolist()
    masses = np.linspace(72000.0, 88000.0, max(1, n // 10)).tolist()
    return {"reserve": reserves, "vehicle.mass_kg": masses}


def rate(vehicle, n, n_jobs, braking=False, backend="threads"):
    with tempfile.TemporaryDirectory() as tmp:
        res = fastrail.sweep(vehicle, "maintalbahn", _grid(n), store=os.path.join(tmp, "s.h5"), n_jobs=n_jobs,
                             progress=False, optimise_braking=braking, backend=backend, settings=fastrail.SearchSettings(method="paper"))
        assert not res.failed, res.failed
        return res.ran / res.wall_s


_MEM = """
import resource, sys, tempfile, os, numpy as np, fastrail
n = int(sys.argv[1])
grid = {{"reserve": np.linspace(0.02, 0.30, 10).tolist(), "vehicle.mass_kg": np.linspace(72000.0, 88000.0, n // 10).tolist()}}
with tempfile.TemporaryDirectory() as tmp:
    fastrail.sweep("vt642", "maintalbahn", grid, store=os.path.join(tmp, "s.h5"), n_jobs={jobs}, progress=False,
                   settings=fastrail.SearchSettings(method="paper"))
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
"""


_END_TO_END = """
import time
t0 = time.perf_counter()
import os, sys, tempfile, numpy as np, fastrail
t_import = time.perf_counter() - t0
grid = {{"reserve": np.linspace(0.02, 0.30, 10).tolist(), "vehicle.mass_kg": np.linspace(72000.0, 88000.0, 4).tolist()}}
with tempfile.TemporaryDirectory() as tmp:
    res = fastrail.sweep("{vehicle}", "maintalbahn", grid, store=os.path.join(tmp, "s.h5"), n_jobs=2, progress=False,
                         backend="{backend}", settings=fastrail.SearchSettings(method="paper"))
assert res.ran == 40, res.failed
print(t_import, time.perf_counter() - t0)
"""


def end_to_end_s(vehicle, backend="threads"):
    """Wall time of a 40-case sweep in a fresh interpreter on 2 workers, from the interpreter's
    first line (imports, worker start and JIT-cache loading included; the cache itself warm), and
    the import's share of it."""
    out = subprocess.run([sys.executable, "-c", _END_TO_END.format(vehicle=vehicle, backend=backend)],
                         capture_output=True, text=True, check=True)
    t_import, total = (float(x) for x in out.stdout.split()[-2:])
    return total, t_import


def peak_rss_mib(n, n_jobs):
    out = subprocess.run([sys.executable, "-c", _MEM.format(jobs=n_jobs), str(n)], capture_output=True, text=True,
                         check=True)
    return float(out.stdout.split()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    ap.add_argument("--quick", action="store_true", help="smaller sweeps, no 1000-case memory run")
    args = ap.parse_args(argv)
    diesel = fastrail.load_vehicle("vt642")
    hybrid = fastrail.load_vehicle("vt642-hybrid")
    t0 = time.perf_counter()
    rate(diesel, 20, 2)  # warm-up: workers, JIT cache
    rate(hybrid, 10, 2)
    res = {"warmup_s": time.perf_counter() - t0}
    n = 60 if args.quick else 200
    res["diesel_journeys_per_s_1_job"] = rate(diesel, n, 1)
    res["diesel_journeys_per_s_2_jobs"] = rate(diesel, n, 2)
    res["diesel_scaling_2_vs_1"] = res["diesel_journeys_per_s_2_jobs"] / res["diesel_journeys_per_s_1_job"]
    res["diesel_journeys_per_s_2_loky"] = rate(diesel, n, 2, backend="loky")
    nh = 20 if args.quick else 40
    res["hybrid1_journeys_per_s_1_job"] = rate(hybrid, nh, 1)
    res["hybrid1_journeys_per_s_2_jobs"] = rate(hybrid, nh, 2)
    res["hybrid1_scaling_2_vs_1"] = res["hybrid1_journeys_per_s_2_jobs"] / res["hybrid1_journeys_per_s_1_job"]
    res["hybrid1_journeys_per_s_2_loky"] = rate(hybrid, nh, 2, backend="loky")
    # end to end: 40 cases in a fresh process, against 40 x the warm per-journey time on 2 workers
    for key, name, warm in (("diesel", "vt642", res["diesel_journeys_per_s_2_jobs"]),
                            ("hybrid1", "vt642-hybrid", res["hybrid1_journeys_per_s_2_jobs"])):
        total, t_import = end_to_end_s(name)
        res[f"{key}_40_cases_end_to_end_s"] = total
        res[f"{key}_40_cases_import_s"] = t_import
        res[f"{key}_40_cases_warm_s"] = 40.0 / warm
        res[f"{key}_end_to_end_vs_warm"] = total / (40.0 / warm)
        res[f"{key}_end_to_end_vs_warm_after_import"] = (total - t_import) / (40.0 / warm)
        res[f"{key}_40_cases_end_to_end_loky_s"] = end_to_end_s(name, "loky")[0]
    if not args.quick:
        res["peak_rss_mib_100_cases"] = peak_rss_mib(100, 2)
        res["peak_rss_mib_1000_cases"] = peak_rss_mib(1000, 2)
    print("fastrail sweep bench (whole Table-I journeys on the Maintalbahn)")
    print(f"  warm-up (worker start, JIT cache load) ........ {res['warmup_s']:7.1f} s")
    print(f"  diesel journeys/s, 1 worker ................... {res['diesel_journeys_per_s_1_job']:7.1f}")
    print(f"  diesel journeys/s, 2 workers .................. {res['diesel_journeys_per_s_2_jobs']:7.1f}  (target >= 20)")
    print(f"  diesel scaling 2 vs 1 workers ................. {res['diesel_scaling_2_vs_1']:7.2f} x  (target >= 1.8)")
    print(f"  diesel journeys/s, 2 loky processes ........... {res['diesel_journeys_per_s_2_loky']:7.1f}")
    print(f"  Hybrid 1 journeys/s, 1 worker ................. {res['hybrid1_journeys_per_s_1_job']:7.1f}")
    print(f"  Hybrid 1 journeys/s, 2 workers ................ {res['hybrid1_journeys_per_s_2_jobs']:7.1f}")
    print(f"  Hybrid 1 scaling 2 vs 1 workers ............... {res['hybrid1_scaling_2_vs_1']:7.2f} x")
    print(f"  Hybrid 1 journeys/s, 2 loky processes ......... {res['hybrid1_journeys_per_s_2_loky']:7.1f}")
    for key, label in (("diesel", "diesel  "), ("hybrid1", "Hybrid 1")):
        print(f"  {label} 40 cases end to end (fresh process) .. {res[key + '_40_cases_end_to_end_s']:7.2f} s"
              f"  (import {res[key + '_40_cases_import_s']:.2f} s; 40 x warm = {res[key + '_40_cases_warm_s']:.2f} s;"
              f" ratio {res[key + '_end_to_end_vs_warm']:.2f}, {res[key + '_end_to_end_vs_warm_after_import']:.2f} after"
              f" the import; target <= 1.3)")
        print(f"  {label} the same on 2 loky processes ......... {res[key + '_40_cases_end_to_end_loky_s']:7.2f} s")
    if not args.quick:
        print(f"  peak RSS, 100 cases ........................... {res['peak_rss_mib_100_cases']:7.0f} MiB")
        print(f"  peak RSS, 1000 cases .......................... {res['peak_rss_mib_1000_cases']:7.0f} MiB")
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return res


if __name__ == "__main__":
    main()
