"""Seeded random lines and controls: every run arrives, and satisfies the invariants."""

import numpy as np
import pytest

import fastrail
from conftest import simple_vehicle
from fastrail.kernels.codes import OK
from fastrail.kernels.section import run
from fastrail.kernels.pack import max_steps_for, pack_section, pack_vehicle
from invariants import check_section


def random_track(rng):
    n = int(rng.integers(2, 5))
    gaps = rng.uniform(200.0, 9000.0, n - 1)
    st = np.concatenate([[0.0], np.cumsum(gaps)])
    cuts = np.sort(rng.uniform(0.0, st[-1], int(rng.integers(0, 5))))
    edges = np.concatenate([[0.0], cuts, [st[-1]]])
    limits = [(a, b, rng.uniform(20.0, 130.0) / 3.6) for a, b in zip(edges[:-1], edges[1:]) if b > a]
    grads = []
    for _ in range(int(rng.integers(0, 4))):
        a = rng.uniform(0.0, st[-1] * 0.9)
        grads.append((a, min(st[-1], a + rng.uniform(100.0, 3000.0)), rng.uniform(-0.03, 0.03)))
    grads.sort()
    clean = []
    for g in grads:  # drop overlaps
        if not clean or g[0] >= clean[-1][1]:
            clean.append(g)
    return fastrail.Track(stations_m=st, speed_limits=limits, gradients=clean, dwell_s=20.0,
                          return_journey=bool(rng.integers(0, 2)))


@pytest.mark.parametrize("seed", range(6))
def test_random_runs_arrive(seed, vt642):
    rng = np.random.default_rng(seed)
    for veh in (vt642, simple_vehicle(regen_fraction=0.2)):
        trk = random_track(rng)
        pv = pack_vehicle(veh)
        for sec in trk.sections:
            ps = pack_section(sec)
            for _ in range(60):
                p, s_cr, q = rng.uniform(0.05, 1.0), rng.uniform(0.0, sec.length_m), rng.uniform(0.3, 1.0)
                r = run(pv, ps, sec.length_m, p, s_cr, q, 0.0, 0.5, max_steps_for(sec))
                assert r.status == OK, (seed, sec.index, p, s_cr, q)
                assert abs(r.s_end_m - sec.length_m) <= 0.5 and np.isfinite(r.time_s) and np.isfinite(r.cost)


@pytest.mark.parametrize("seed", range(4))
def test_random_journeys_optimise(seed, vt642):
    rng = np.random.default_rng(100 + seed)
    trk = random_track(rng)
    fast = fastrail.time_optimal(vt642, trk, method="paper")
    opt = fastrail.optimise(vt642, trk, reserve=float(rng.uniform(0.02, 0.3)), n_jobs=1, method="paper")
    reserve = opt.settings["reserve"]
    for sec, f, o in zip(trk.sections, fast.sections, opt.sections):
        check_section(vt642, sec, f)
        check_section(vt642, sec, o, target=(1 + reserve) * f.time_s)
