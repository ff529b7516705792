"""fastrail benchmarks: step cost, evaluation rate, Table I wall time, workers, and the Python twin.

    python bench/bench.py [--repeat 7] [--json bench/results/bench.json] [--quick]

Every figure is a median over ``--repeat`` runs after a warm-up call, so compile time never enters
a timed figure; compile and cache-load times are reported on their own, measured in fresh
processes. Ratios (1 vs 2 workers, kernel vs the plain-Python twin of the step loop) are measured
in the same run.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

import fastrail
from fastrail.kernels.layout import NREC
from fastrail.kernels.search import optimise_section
from fastrail.kernels.section import NO_COAST, simulate
from fastrail.kernels.pack import max_steps_for, pack_limits, pack_section, pack_vehicle


@numba.njit(cache=False)
def _many_runs(veh, sec, length, p_va, s_cr, max_steps, n, x, soc0):
    """n simulations inside compiled code: the step cost without Python call overhead."""
    steps = 0
    empty = np.empty((NREC, 0))
    for _ in range(n):
        steps += simulate(veh, sec, length, p_va, s_cr, 1.0, x, soc0, max_steps, empty).steps
    return steps


def median_time(fn, repeat):
    fn()  # warm-up: compilation and caches stay out of the figure
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def tractive_effort_vehicle():
    """The benchmark's simple vehicle as a tractive-effort vehicle: its caps min(94.4 kN, 440 kW / v)
    as an effort curve every 1 km/h to 120 km/h (the table is that curve exactly), same body."""
    from fastrail.vehicles.resistance import Davis

    curve = [(k / 3.6, min(94400.0, 440e3 / (k / 3.6)) if k else 94400.0) for k in range(121)]
    return fastrail.TractiveEffortVehicle(mass_kg=88000.0, rot_factor=1.08, effort_curve=curve, brake_decel_m_s2=0.9,
                                          resistance=Davis(2070.0, 0.0, 3.3), efficiency=0.3, speed_max_m_s=33.33)


def ns_per_step(vehicle, track, repeat, x=0.0, soc0=0.5):
    """Median ns per simulated 1 s step over every subsection, time-optimal and coasting runs."""
    veh = pack_vehicle(vehicle)
    cases = []
    for sec in track.sections:
        cases.append((pack_section(sec), sec.length_m, 1.0, NO_COAST, max_steps_for(sec)))
        cases.append((pack_section(sec), sec.length_m, 0.7, 0.5 * sec.length_m, max_steps_for(sec)))
    n = 200
    steps = sum(_many_runs(veh, c[0], c[1], c[2], c[3], c[4], 1, x, soc0) for c in cases) * n

    def go():
        for c in cases:
            _many_runs(veh, c[0], c[1], c[2], c[3], c[4], n, x, soc0)

    t = median_time(go, repeat)
    return 1e9 * t / steps, steps


def evaluations_per_s(vehicle, track, repeat):
    """Subsection evaluations per second inside the compiled searches (one Table I optimisation)."""
    veh = pack_vehicle(vehicle)
    fast = fastrail.time_optimal(vehicle, track, method="paper")
    s = fastrail.SearchSettings(method="paper")
    items = [(pack_section(sec), sec.length_m, 1.1 * f.time_s, pack_limits(s, max_steps_for(sec)))
             for sec, f in zip(track.sections, fast.sections)]
    sims = []

    def go():
        sims.clear()
        for ps, length, target, lim in items:
            r = optimise_section(veh, ps, length, 1.0, target, 0.5, False, lim)
            sims.append(r.simulations)

    t = median_time(go, repeat)
    return sum(sims) / t, sum(sims), t


def table_i_warm(vehicle, track, n_jobs, repeat):
    def go():
        fastrail.time_optimal(vehicle, track, method="paper")
        fastrail.optimise(vehicle, track, reserve=0.10, n_jobs=n_jobs, method="paper")

    return median_time(go, repeat)


def hybrid_warm(hybrid, track, n_jobs, repeat, braking):
    """A whole Hybrid 1 or Hybrid 2 journey (26 subsections), warm."""
    return median_time(lambda: fastrail.optimise(hybrid, track, reserve=0.10, n_jobs=n_jobs,
                                                 optimise_braking=braking, method="paper"), repeat)


_COLD = """
import time
t0 = time.perf_counter()
import fastrail
t1 = time.perf_counter()
v = fastrail.load_vehicle("vt642"); tr = fastrail.load_track("maintalbahn")
fastrail.time_optimal(v, tr, method="paper"); fastrail.optimise(v, tr, reserve=0.10, n_jobs={jobs}, method="paper")
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def table_i_cold(n_jobs, fresh_cache):
    env = dict(os.environ)
    tmp = None
    if fresh_cache:
        tmp = tempfile.TemporaryDirectory()
        env["NUMBA_CACHE_DIR"] = tmp.name
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _COLD.format(jobs=n_jobs)], env=env, capture_output=True,
                         text=True, check=True)
    wall = time.perf_counter() - t0
    if tmp:
        tmp.cleanup()
    imp, run = (float(x) for x in out.stdout.split())
    return {"process_wall_s": wall, "import_s": imp, "table_i_s": run}


def python_twin_ratio(vehicle, track, indices):
    """The same subsection simulations (time-optimal and coasting) through the kernel's step loop
    and the plain-Python twin; the twin's totals are checked against the kernel's."""
    from fastrail.testing.twin import simulate_reference

    veh = pack_vehicle(vehicle)
    t_kernel = t_python = 0.0
    for i in indices:
        sec = track.sections[i]
        ps, ms = pack_section(sec), max_steps_for(sec)
        for p_va, s_cr in ((1.0, NO_COAST), (0.7, 0.5 * sec.length_m)):
            n = 200  # runs inside compiled code: the kernel's figure without Python call overhead
            t_kernel += median_time(lambda: _many_runs(veh, ps, sec.length_m, p_va, s_cr, ms, n, 0.0, 0.5), 5) / n
            t_python += median_time(lambda: simulate_reference(vehicle, sec, p_va, s_cr, max_steps=ms), 3)
            ref, _ = simulate_reference(vehicle, sec, p_va, s_cr, max_steps=ms)
            ker = simulate(veh, ps, sec.length_m, p_va, s_cr, 1.0, 0.0, 0.5, ms, np.zeros((NREC, 0)))
            assert np.isclose(ref.cost, ker.cost, rtol=1e-9), "twin and kernel disagree"
    return t_python / t_kernel, t_kernel, t_python


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    ap.add_argument("--quick", action="store_true", help="fewer repeats, one twin section, no cold runs")
    args = ap.parse_args(argv)
    repeat = 3 if args.quick else args.repeat
    vehicle, track = fastrail.load_vehicle("vt642"), fastrail.load_track("maintalbahn")
    simple = fastrail.SimpleVehicle(mass_kg=88000.0, rot_factor=1.08, force_max_n=94400.0, power_max_w=440e3,
                                    brake_decel_m_s2=0.9, davis_a_n=2070.0, davis_b_n_s_m=0.0,
                                    davis_c_n_s2_m2=3.3, efficiency=0.3, speed_max_m_s=33.33)
    res = {"machine": {"python": platform.python_version(), "numba": numba.__version__,
                       "cpus": os.cpu_count(), "platform": platform.platform()}}
    ns, steps = ns_per_step(vehicle, track, repeat)
    res["ns_per_step_diesel"] = ns
    res["ns_per_step_simple"], _ = ns_per_step(simple, track, repeat)
    res["ns_per_step_tractive_effort"], _ = ns_per_step(tractive_effort_vehicle(), track, repeat)
    rate, sims, t_eval = evaluations_per_s(vehicle, track, repeat)
    res["evaluations_per_s"] = rate
    res["evaluations_per_table_i"] = sims
    res["table_i_search_only_s"] = t_eval
    res["table_i_warm_s_1_job"] = table_i_warm(vehicle, track, 1, repeat)
    res["table_i_warm_s_2_jobs"] = table_i_warm(vehicle, track, 2, repeat)
    res["speedup_2_vs_1_jobs"] = res["table_i_warm_s_1_job"] / res["table_i_warm_s_2_jobs"]
    hybrid = fastrail.load_vehicle("vt642-hybrid")
    res["ns_per_step_hybrid"], _ = ns_per_step(hybrid, track, repeat, x=0.2, soc0=hybrid.battery.soc_start)
    h_rep = max(1, repeat // 3)
    res["hybrid_1_warm_s_2_jobs"] = hybrid_warm(hybrid, track, 2, h_rep, False)
    res["hybrid_2_warm_s_1_job"] = hybrid_warm(hybrid, track, 1, h_rep, True)
    res["hybrid_2_warm_s_2_jobs"] = hybrid_warm(hybrid, track, 2, h_rep, True)
    res["hybrid_2_speedup_2_vs_1_jobs"] = res["hybrid_2_warm_s_1_job"] / res["hybrid_2_warm_s_2_jobs"]
    if not args.quick:
        table_i_cold(1, fresh_cache=False)  # make sure the cache is populated
        res["cold_with_cache_1_job"] = table_i_cold(1, fresh_cache=False)
        res["cold_with_cache_2_jobs"] = table_i_cold(2, fresh_cache=False)
        res["cold_no_cache_1_job"] = table_i_cold(1, fresh_cache=True)
    ratio, tk, tp = python_twin_ratio(vehicle, track, [1] if args.quick else [1, 6, 24])
    res["python_twin_over_kernel"] = ratio
    res["twin_sections_kernel_s"], res["twin_sections_python_s"] = tk, tp

    print(f"fastrail bench ({res['machine']['cpus']} CPUs, numba {numba.__version__}); medians of {repeat}")
    print(f"  ns per simulated 1 s step, diesel VT642 ........ {res['ns_per_step_diesel']:8.1f}  (target <= 60)")
    print(f"  ns per simulated 1 s step, simple vehicle ...... {res['ns_per_step_simple']:8.1f}")
    print(f"  ns per simulated 1 s step, tractive effort ..... {res['ns_per_step_tractive_effort']:8.1f}")
    print(f"  subsection evaluations per second .............. {rate:10.0f}  ({sims} per Table I)")
    print(f"  Table I warm, 1 worker ......................... {res['table_i_warm_s_1_job']:8.3f} s")
    print(f"  Table I warm, 2 workers ........................ {res['table_i_warm_s_2_jobs']:8.3f} s  (target <= 0.5)")
    print(f"  speedup 2 vs 1 workers ......................... {res['speedup_2_vs_1_jobs']:8.2f} x")
    print(f"  ns per simulated 1 s step, hybrid .............. {res['ns_per_step_hybrid']:8.1f}  (target <= 100)")
    print(f"  Hybrid 1 journey warm, 2 workers ............... {res['hybrid_1_warm_s_2_jobs']:8.3f} s")
    print(f"  Hybrid 2 journey warm, 1 worker ................ {res['hybrid_2_warm_s_1_job']:8.3f} s")
    print(f"  Hybrid 2 journey warm, 2 workers ............... {res['hybrid_2_warm_s_2_jobs']:8.3f} s  (target <= 5)")
    print(f"  Hybrid 2 speedup 2 vs 1 workers ................ {res['hybrid_2_speedup_2_vs_1_jobs']:8.2f} x"
          "  (target >= 1.8)")
    if not args.quick:
        for key in ("cold_with_cache_1_job", "cold_with_cache_2_jobs", "cold_no_cache_1_job"):
            c = res[key]
            print(f"  Table I cold, {key[5:]:<22} process {c['process_wall_s']:6.2f} s = import "
                  f"{c['import_s']:.2f} s + run {c['table_i_s']:.2f} s (compile/load included)")
    print(f"  plain-Python twin / kernel, same simulations ... {ratio:8.0f} x  (target >= 100)")
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
        print(f"  written to {args.json}")
    return res


if __name__ == "__main__":
    main()
