"""Side-by-side step cost and cold compile time of this checkout against another one (e.g. the code
before a kernel-interface change).

    python bench/bench_interface.py --ref /path/to/other/checkout [--pairs 5] [--repeat 5] [--no-compile]

Every figure is measured in fresh processes, the two checkouts in turn (A B A B ...), and the ratio
new / ref is taken pair by pair, so a drift of the machine's speed cancels; medians are reported.

* ns per simulated 1 s step (diesel VT642, parallel hybrid, simple vehicle; the tractive-effort vehicle
  of ``bench.tractive_effort_vehicle`` where the checkout has it): each checkout's own
  ``bench.ns_per_step`` (``simulate`` called from compiled code, a median of 3 after a warm-up), the
  least of ``--repeat`` such figures per process (the families in turn; on a shared machine other
  processes only ever add time);
* cold compile: import, ``time_optimal`` and ``optimise`` of Table I (diesel) in a fresh process
  with an empty ``NUMBA_CACHE_DIR``, then one ``run`` per other family (simple, hybrid): wall times
  and the process's CPU time (``cpu_s``, the robust figure on a shared machine: compiling is serial);
* warm start: the same in a second process on that cache (it must load, not compile).

The cold snippet uses only what the old and the new interface share, so any two checkouts of fastrail
with a ``bench/bench.py`` can be compared.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent

_SIMPLE = """fastrail.SimpleVehicle(mass_kg=88000.0, rot_factor=1.08, force_max_n=94400.0, power_max_w=440e3,
    brake_decel_m_s2=0.9, davis_a_n=2070.0, davis_b_n_s_m=0.0, davis_c_n_s2_m2=3.3, efficiency=0.3,
    speed_max_m_s=33.33)"""

# each checkout's own bench.ns_per_step (simulate called from compiled code, medians after a warm-up)
_STEPS = r"""
import json, sys
sys.path.insert(0, BENCH_DIR)
import fastrail
import bench
from bench import ns_per_step
track = fastrail.load_track("maintalbahn")
hybrid = fastrail.load_vehicle("vt642-hybrid")
cases = {"diesel": (fastrail.load_vehicle("vt642"), 0.0, 0.5), "hybrid": (hybrid, 0.2, hybrid.battery.soc_start),
         "simple": (SIMPLE, 0.0, 0.5)}
if hasattr(bench, "tractive_effort_vehicle"):  # a checkout with the tractive-effort vehicle
    cases["tractive_effort"] = (bench.tractive_effort_vehicle(), 0.0, 0.5)
# the least of REPEAT medians, the families in turn: other processes on a shared machine only ever add
out = {k: [] for k in cases}
for _ in range(REPEAT):
    for k, (v, x, soc0) in cases.items():
        out[k].append(ns_per_step(v, track, 3, x=x, soc0=soc0)[0])
out = {k: min(v) for k, v in out.items()}
print(json.dumps(out))
"""

_COLD = r"""
import json, time
c0 = time.process_time()
t0 = time.perf_counter()
import fastrail
from fastrail.kernels.section import NO_COAST, run, simulate
try:
    from fastrail.kernels.pack import max_steps_for, pack_section, pack_vehicle
except ImportError:  # checkouts before the package layout
    from fastrail.packing import max_steps_for, pack_section, pack_vehicle
t1 = time.perf_counter()
track = fastrail.load_track("maintalbahn")
fastrail.time_optimal(fastrail.load_vehicle("vt642"), track, method="paper")
fastrail.optimise(fastrail.load_vehicle("vt642"), track, reserve=0.10, n_jobs=1, method="paper")
t2 = time.perf_counter()
sec = track.sections[0]
for v in (SIMPLE, fastrail.load_vehicle("vt642-hybrid")):
    run(pack_vehicle(v), pack_section(sec), sec.length_m, 1.0, NO_COAST, 1.0, 0.0, 0.5, max_steps_for(sec))
t3 = time.perf_counter()
hits = sum(run.stats.cache_hits.values()) + sum(simulate.stats.cache_hits.values())
print(json.dumps({"import_s": t1 - t0, "table_i_s": t2 - t1, "other_families_s": t3 - t2, "total_s": t3 - t0,
                  "cpu_s": time.process_time() - c0, "cache_hits": hits}))
""".replace("SIMPLE", _SIMPLE)


def run_in_checkout(tree, code, env_extra=None):
    """Run ``code`` in a fresh process on checkout ``tree``'s sources; its last stdout line as JSON."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(Path(tree) / "src")
    env.update(env_extra or {})
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
                         cwd=tempfile.gettempdir())
    return json.loads(out.stdout.strip().splitlines()[-1])


def checkout_parser(doc):
    """The argument parser of a side-by-side bench: ``--ref`` (the other checkout), ``--new``, ``--json``."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--ref", required=True, help="the other checkout (its src/ is put on PYTHONPATH)")
    ap.add_argument("--new", default=str(HERE), help="this checkout (default: the one holding this script)")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    return ap


def _cold(tree):
    """(cold figures, warm figures): a fresh empty cache, then a second process on it."""
    with tempfile.TemporaryDirectory() as cache:
        cold = run_in_checkout(tree, _COLD, {"NUMBA_CACHE_DIR": cache})
        warm = run_in_checkout(tree, _COLD, {"NUMBA_CACHE_DIR": cache})
    return cold, warm


def _summary(pairs, key):
    ref = [p[0][key] for p in pairs]
    new = [p[1][key] for p in pairs]
    ratios = [n / r for r, n in zip(ref, new)]
    return {"ref_median": statistics.median(ref), "new_median": statistics.median(new),
            "ratio_median": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios)}


def main(argv=None):
    ap = checkout_parser(__doc__)
    ap.add_argument("--pairs", type=int, default=5, help="A B pairs per figure (default 5)")
    ap.add_argument("--repeat", type=int, default=5, help="timed rounds per step-cost process (default 5)")
    ap.add_argument("--no-compile", action="store_true", help="skip the cold compile figures")
    args = ap.parse_args(argv)
    res = {"ref": args.ref, "new": args.new, "pairs": args.pairs}
    steps = _STEPS.replace("REPEAT", str(args.repeat)).replace("SIMPLE", _SIMPLE)
    step_pairs = []
    for i in range(args.pairs):
        a = run_in_checkout(args.ref, steps.replace("BENCH_DIR", repr(str(Path(args.ref) / "bench"))))
        b = run_in_checkout(args.new, steps.replace("BENCH_DIR", repr(str(Path(args.new) / "bench"))))
        step_pairs.append((a, b))
        print(f"  pair {i + 1}: ns/step ref {a} new {b}", flush=True)
    for fam in ("diesel", "hybrid", "simple"):
        res[f"ns_per_step_{fam}"] = _summary(step_pairs, fam)
    te = [b["tractive_effort"] for _, b in step_pairs if "tractive_effort" in b]
    if te:  # this checkout only (the reference may not have it)
        res["ns_per_step_tractive_effort_new"] = statistics.median(te)
    if not args.no_compile:
        cold_pairs, warm_pairs = [], []
        for i in range(args.pairs):
            ca, wa = _cold(args.ref)
            cb, wb = _cold(args.new)
            cold_pairs.append((ca, cb))
            warm_pairs.append((wa, wb))
            print(f"  pair {i + 1}: cold ref {ca['total_s']:.1f} s (cpu {ca['cpu_s']:.1f}) new {cb['total_s']:.1f} s "
                  f"(cpu {cb['cpu_s']:.1f}); warm ref "
                  f"{wa['total_s']:.1f} s (cache hits {wa['cache_hits']}) new {wb['total_s']:.1f} s "
                  f"(cache hits {wb['cache_hits']})", flush=True)
        for key in ("cpu_s", "total_s", "table_i_s", "other_families_s"):
            res[f"cold_{key}"] = _summary(cold_pairs, key)
        res["warm_total_s"] = _summary(warm_pairs, "total_s")
        res["warm_cache_hits_new"] = [w[1]["cache_hits"] for w in warm_pairs]
    print(f"fastrail interface bench: new = {args.new}, ref = {args.ref}; medians of {args.pairs} pairs, "
          "ratio = new / ref pair by pair (min-max)")
    for key, v in res.items():
        if key == "ns_per_step_tractive_effort_new":
            print(f"  {key:<28} new {v:9.2f}")
        if isinstance(v, dict):
            print(f"  {key:<28} ref {v['ref_median']:9.2f}  new {v['new_median']:9.2f}  ratio "
                  f"{v['ratio_median']:.3f} ({v['ratio_min']:.3f}-{v['ratio_max']:.3f})")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return res


if __name__ == "__main__":
    main()
