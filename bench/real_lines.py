"""Issue 14: the regime families against the DP reference on the shapes real lines are made of.

    python bench/real_lines.py [--reserves 0.05,0.10,0.20] [--regen 0.0]

The simple test vehicle of tests/conftest.py (80 t, 600 kW, 90 kN) on the single-subsection lines of
tests/test_regimes.py and one with a 4 % climb before the stop, at the paper method's minimum running
time x (1 + reserve): the energy of ``method="paper"`` and ``method="eco"`` above the DP reference
(``fastrail.optimal_reference``, grid 40 m x 0.01 m/s^2, its cost on the 2x refined grid; "ref. change"
is the change from the grid to the refined one; "ms": one optimise call, warm, the least of 3). Negative gaps within the DP's grid error are the DP's
discretisation, not a heuristic below the optimum.
"""

import argparse
import time

import fastrail
from fastrail.studies.optimal_reference import DPGrid, optimal_reference
from fastrail.track import KMH


def line(length_m, limit_kmh, gradients=(), limits=None):
    return fastrail.Track(stations_m=[0.0, length_m], speed_limits=limits or [(0.0, length_m, limit_kmh * KMH)],
                          gradients=list(gradients), return_journey=False)


LINES = {
    "level 6 km": line(6000.0, 120.0),
    "6 km, 80 km/h limit drop": line(6000.0, 120.0, limits=[(0, 2500, 120 * KMH), (2500, 3500, 80 * KMH),
                                                           (3500, 6000, 120 * KMH)]),
    "8 km, 2.5 % descent": line(8000.0, 100.0, [(2000, 5000, -0.025)]),
    "6 km hump (2 % up, 2.5 % down)": line(6000.0, 100.0, [(1000, 2500, 0.02), (2500, 4000, -0.025)]),
    "6 km dip (2 % down, 2 % up)": line(6000.0, 100.0, [(1500, 3000, -0.02), (3000, 4500, 0.02)]),
    "6 km, 4 % climb before the stop": line(6000.0, 120.0, [(4500, 6000, 0.04)]),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reserves", default="0.05,0.10,0.20")
    ap.add_argument("--regen", type=float, default=0.0, help="the vehicle's regen_fraction")
    args = ap.parse_args()
    vehicle = fastrail.SimpleVehicle(mass_kg=80000.0, rot_factor=1.06, force_max_n=90000.0, power_max_w=600e3,
                                     brake_decel_m_s2=0.8, davis_a_n=1500.0, davis_b_n_s_m=30.0, davis_c_n_s2_m2=5.0,
                                     efficiency=0.85, regen_fraction=args.regen, speed_max_m_s=40.0)
    print(f"simple vehicle, regen_fraction {args.regen}: energy above the DP reference [%]")
    print(f"{'line':34s} {'reserve':>7s} {'paper':>8s} {'eco':>8s} {'ref. change':>11s} {'paper ms':>8s} {'eco ms':>7s}")
    for name, track in LINES.items():
        for reserve in (float(r) for r in args.reserves.split(",")):
            t = fastrail.time_optimal(vehicle, track, method="paper").sections[0].time_s * (1.0 + reserve)
            runs = {}
            for method in ("paper", "eco"):  # once to compile, then the least of three (warm)
                best = float("inf")
                for _ in range(4):
                    t0 = time.perf_counter()
                    runs[method] = fastrail.optimise(vehicle, track, running_times_s=[t], n_jobs=1, method=method)
                    best = min(best, 1e3 * (time.perf_counter() - t0))
                runs[method + "_ms"] = best
            paper, eco = runs["paper"].sections[0], runs["eco"].sections[0]
            ref = optimal_reference(vehicle, track, 0, t, grid=DPGrid(40.0, 0.01))
            gap = lambda e: 100.0 * (e / ref.refined_cost - 1.0)  # noqa: E731
            print(f"{name:34s} {reserve:7.2f} {gap(paper.energy_j):+8.2f} {gap(eco.energy_j):+8.2f} "
                  f"{100.0 * ref.refinement_change:+11.2f} {runs['paper_ms']:8.1f} {runs['eco_ms']:7.1f}", flush=True)


if __name__ == "__main__":
    main()
