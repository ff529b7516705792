"""Hybrid energy management: ns per step, constant split vs ECMS, and the journey wall time of every
strategy x SOC balance with n_jobs=2 (warm-up first, medians).

Run: ``PYTHONPATH=src python bench/bench_ecms.py [--repeat N]``.
"""

import argparse

import fastrail
from bench import median_time, ns_per_step
from fastrail.studies.strategies import COMBINATIONS


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    hybrid = fastrail.load_vehicle("vt642-hybrid")
    track = fastrail.load_track("maintalbahn")
    soc0 = hybrid.battery.soc_start
    # x = 0: the constant split drives half on the M/G; ECMS at s = s0, where it mixes its choices
    ns_c, steps = ns_per_step(hybrid, track, args.repeat, x=0.3, soc0=soc0)
    ns_e, _ = ns_per_step(hybrid.replace(strategy="ecms"), track, args.repeat, x=0.0, soc0=soc0)
    print(f"ns/step over {steps} steps: constant x=0.3 {ns_c:.1f}, ECMS x=0 {ns_e:.1f} (ratio {ns_e / ns_c:.2f})")
    for strategy, balance in COMBINATIONS:
        t = median_time(lambda: fastrail.optimise(hybrid, track, n_jobs=2, strategy=strategy, soc_balance=balance, method="paper"),
                        max(1, args.repeat // 2))
        print(f"journey {strategy:<9} {balance:<11} n_jobs=2: {t:.2f} s")


if __name__ == "__main__":
    main()
