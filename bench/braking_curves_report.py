"""Issue 14 item 1: what the "curve" braking method changes, for the report.

    PYTHONPATH=src python bench/braking_curves_report.py

* Table I (vt642 on maintalbahn, reserve 10 %) with braking="paper" and "curve", and the time-optimal
  running time per subsection (the built-in line is level: the change is the running resistance the
  curve brakes with, on top of b);
* the regen-only intercity train of tests/test_braking_curves.py on its 48 km line: minimum running
  time of both methods against the independent ODE minimum-time integration there.
"""

import sys
import time
from pathlib import Path

import fastrail

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))


def table_i():
    veh, trk = fastrail.load_vehicle("vt642"), fastrail.load_track("maintalbahn")
    rows = {}
    for br in ("paper", "curve"):
        t0 = time.perf_counter()
        f = fastrail.time_optimal(veh, trk, braking=br, method="paper")
        o = fastrail.optimise(veh, trk, reserve=0.10, n_jobs=1, braking=br, method="paper")
        rows[br] = (f, o)
        print(f"Table I, braking={br}: time-optimal {f.distance_m:.0f} m {f.time_s:.1f} s {f.fuel_l:.2f} l | "
              f"fuel-optimised {o.time_s:.1f} s {o.fuel_l:.2f} l, saving {o.saving_vs(f):.2f} % "
              f"({time.perf_counter() - t0:.0f} s)")
    (fp, _), (fc, _) = rows["paper"], rows["curve"]
    dt = [c.time_s - p.time_s for p, c in zip(fp.sections, fc.sections)]
    print(f"  time-optimal running time per subsection, curve - paper: {min(dt):+.2f} .. {max(dt):+.2f} s; "
          f"largest gradient on the line: {max(abs(float(g)) for s in trk.sections for g in s.grade):.4f}")


def intercity():
    from fastrail.track import KMH
    from test_braking_curves import INTERCITY, INTERCITY_LINE, ode_minimum_time_s

    veh = INTERCITY.on_line(160 * KMH)
    ode = sum(ode_minimum_time_s(veh, s) for s in INTERCITY_LINE.sections)
    for br in ("paper", "curve"):
        t = fastrail.time_optimal(INTERCITY, INTERCITY_LINE, braking=br, method="paper").running_time_s
        print(f"regen-only intercity, 48 km: braking={br} minimum {t:.1f} s, ODE {ode:.1f} s ({t / ode - 1:+.2%})")


if __name__ == "__main__":
    table_i()
    intercity()
