"""The searches' restarted runs side by side with another checkout: ns per simulated step of a run that goes
on from the state saved at its cruise end (``kernels.section.run_from``, the s_cr bisections' shared prefix),
and of the same run from departure, for the paper's, the braking-curve and the eco section records.

    python bench/bench_restarts.py --ref /path/to/other/checkout [--pairs 3]

The VT642 on every subsection of the Maintalbahn, p_va = 0.9, cruise end at 60 % of the subsection: the
restarted part is the coast and the braking, what most of a search's runs simulate. The runs are called
from compiled code (no Python call per run), each checkout with its own kernels and the same harness;
fresh processes, the checkouts in turn (A B A B ...), the least of 3 timings per process, and the
ratio new / ref pair by pair (medians).
"""

import statistics

from bench_interface import checkout_parser, run_in_checkout

_CODE = r"""
import json, time
import numba
import numpy as np
import fastrail
from fastrail.kernels.pack import max_steps_for, pack_vehicle
from fastrail.kernels.pack_braking import packed_section
from fastrail.kernels.section import STATE_SIZE, ST_K, run_from


@numba.njit
def many(veh, sec, length, s_cr, max_steps, start, n):
    keep = np.zeros((0, 0))
    steps = 0
    for _ in range(n):
        steps += run_from(veh, sec, length, 0.9, s_cr, 1.0, 0.0, 0.5, max_steps, start, keep).steps
    return steps


vehicle, track = fastrail.load_vehicle("vt642"), fastrail.load_track("maintalbahn")
veh = pack_vehicle(vehicle)
none = np.zeros((0, 0))
out = {}
for kind in ("paper", "curve", "eco"):
    cases = []
    for sec in track.sections:
        psec, n_max = packed_section(sec, vehicle, kind, 1.0), max_steps_for(sec)
        saved = np.zeros((1, STATE_SIZE))
        r = run_from(veh, psec, sec.length_m, 0.9, 0.6 * sec.length_m, 1.0, 0.0, 0.5, n_max, none, saved)
        cases.append((psec, sec.length_m, 0.6 * sec.length_m, n_max, saved, r.steps - saved[0, ST_K], r.steps))
    for label, start_of, steps_of in (("restarted", lambda c: c[4], lambda c: c[5]),
                                      ("from_departure", lambda c: none, lambda c: c[6])):
        for c in cases:
            many(veh, c[0], c[1], c[2], c[3], start_of(c), 1)  # compile / load, warm
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            for c in cases:
                many(veh, c[0], c[1], c[2], c[3], start_of(c), 200)
            best = min(best, time.perf_counter() - t0)
        out[f"{kind}_{label}"] = 1e9 * best / (200 * sum(steps_of(c) for c in cases))
print(json.dumps(out))
"""


def main(argv=None):
    ap = checkout_parser(__doc__)
    ap.add_argument("--pairs", type=int, default=3)
    args = ap.parse_args(argv)
    pairs = []
    for i in range(args.pairs):
        ref, new = run_in_checkout(args.ref, _CODE), run_in_checkout(args.new, _CODE)
        pairs.append((ref, new))
        print(f"  pair {i + 1}: " + "; ".join(f"{k} ref {ref[k]:.1f} new {new[k]:.1f}" for k in ref))
    print(f"ns per step, new = {args.new}, ref = {args.ref}; medians of {args.pairs} pairs, ratio pair by pair")
    for k in pairs[0][0]:
        ratios = [n[k] / r[k] for r, n in pairs]
        print(f"  {k:22s} ref {statistics.median(r[k] for r, _ in pairs):6.1f}  "
              f"new {statistics.median(n[k] for _, n in pairs):6.1f}  ratio {statistics.median(ratios):.3f} "
              f"({min(ratios):.3f}-{max(ratios):.3f})")


if __name__ == "__main__":
    main()
