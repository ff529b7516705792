"""Bench of the DP reference (fastrail.optimal_reference): compile time apart, then one short and
the longest built-in subsection at the default grid and its 2x refinement (median of repeats).

Run: PYTHONPATH=src python bench/bench_dp.py   (about 2 min on one core)
"""

import statistics
import time

import fastrail
from fastrail.studies.optimal_reference import DEFAULT_GRID, solve_section, hull_cost, minimum_running_time_s
from fastrail.solve.sections import fastest_rows


def timed(vehicle, section, target, grid, repeats):
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _, fast, slow, _ = solve_section(vehicle, section, target, grid)
        out.append(time.perf_counter() - t0)
    return statistics.median(out), hull_cost(fast, slow, target), fast.time_s


def main():
    veh, trk = fastrail.load_vehicle("vt642"), fastrail.load_track("maintalbahn")
    t0 = time.perf_counter()
    fastrail.optimal_reference(veh, trk, 1, 1.1 * minimum_running_time_s(veh, trk, 1),
                               grid=fastrail.DPGrid(100.0, 0.05), refine=False)
    print(f"warm-up (compile or cache load): {time.perf_counter() - t0:.2f} s")
    t_min = [t for t, _ in fastest_rows(veh, trk)]
    longest = max(range(len(trk.sections)), key=lambda i: trk.sections[i].length_m)
    for idx in (0, longest):
        sec = trk.sections[idx]
        target = 1.1 * t_min[idx]
        base = timed(veh, sec, target, DEFAULT_GRID, 3)
        fine = timed(veh, sec, target, DEFAULT_GRID.refined(), 1)
        print(f"subsection {idx} ({sec.length_m:.0f} m, target {target:.1f} s):")
        for name, g, (sec_s, fuel, t) in (("default", DEFAULT_GRID, base), ("2x refined", DEFAULT_GRID.refined(), fine)):
            print(f"  {name:>10}: ds = {g.ds_m:g} m, da = {g.da_m_s2:g} m/s^2: {sec_s:6.2f} s, fuel {fuel:.4f} kg, "
                  f"profile time {t:.2f} s")
        print(f"  change under refinement: {100 * (fine[1] - base[1]) / base[1]:+.3f} %")


if __name__ == "__main__":
    main()
