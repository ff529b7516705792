"""Cost of the optimal time allocation against a uniform optimisation, measured in one run.

    python bench/bench_allocation.py [--repeat 5] [--jobs 2]

Both figures are medians after a warm-up call (compilation stays out). The issue's target: the
allocation adds at most 2x the cost of a uniform optimisation (ratio allocation / uniform <= 3).
"""

import argparse
import statistics
import time

import fastrail


def median_time(fn, repeat):
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    track = fastrail.load_track("maintalbahn")
    print(f"{'vehicle':<22}{'uniform [s]':>12}{'optimal [s]':>12}{'ratio':>8}{'V uniform [l]':>15}"
          f"{'V optimal [l]':>15}{'saving [%]':>12}")
    for name, braking in (("vt642", False), ("vt642-hybrid", False), ("vt642-hybrid", True)):
        veh = fastrail.load_vehicle(name)
        t_u = median_time(lambda: fastrail.optimise(veh, track, n_jobs=args.jobs, optimise_braking=braking, method="paper"),
                          args.repeat)
        t_a = median_time(lambda: fastrail.allocate_time(veh, track, n_jobs=args.jobs, optimise_braking=braking, method="paper"),
                          args.repeat)
        a = fastrail.allocate_time(veh, track, n_jobs=args.jobs, optimise_braking=braking, method="paper")
        label = name + (" (q opt.)" if braking else "")
        print(f"{label:<22}{t_u:>12.3f}{t_a:>12.3f}{t_a / t_u:>8.2f}{a.uniform.fuel_l:>15.2f}{a.optimal.fuel_l:>15.2f}"
              f"{a.extra_saving_pct:>12.2f}")


if __name__ == "__main__":
    main()
