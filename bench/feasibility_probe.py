"""Feasibility probe of issue 18 ("never refuse a feasible timetable").

Measures how often ``fastrail.optimise`` refuses ordinary journeys, and why. For every vehicle kind
it optimises ``--n`` seeded random journeys (the same lines and reserves for every kind) and sorts
each outcome into one class:

* ``optimised`` -- every subsection met its running time, ``|SectionResult.time_s - target_time_s|
  <= settings.time_tol_s`` (hybrids also ``|soc_end - soc_start| <= settings.soc_tol``);
* ``soc-carried`` -- a hybrid optimised with the deficit rule (``solve.sections.carry_deficits``): a
  subsection that cannot balance carries its deficit, later ones recover it, the journey ends at
  the starting SOC;
* ``missed-time`` / ``soc-unbalanced`` -- ``optimise`` returned, but not within those tolerances;
* ``refused-feasible`` -- refused with "running time ... cannot be met" although that target is at
  least the subsection's own time-optimal running time (``fastrail.time_optimal`` of the vehicle):
  a feasible request refused, the bug of the issue;
* ``refused-infeasible`` -- the same refusal for a target below the vehicle's own time-optimal time
  (a hybrid runs its diesel's times; legitimate);
* ``battery-unbalanced`` -- "the battery cannot be balanced";
* ``start-up-gradient`` -- an uphill too steep to start on (legitimate);
* ``vehicle-refused`` -- the drawn vehicle itself was refused (e.g. a regen-only brake too weak);
* ``other`` -- anything else; the message class (numbers replaced by ``#``) is printed.

It prints the issue's table, the issue's reproduction case and totals; ``--json PATH`` writes one
record per journey (kind, vehicle parameters, seed, journey number, the whole line, reserve,
outcome, message), and ``--replay PATH`` re-runs the non-optimised records of such a file exactly.

Journeys (``random_line``; line j of seed s uses ``numpy.random.default_rng([s, j])``):

* stations: 2-6 (uniform integer), gaps uniform 400-6000 m, positions rounded to 1 m;
* speed limits: 0-4 cuts (uniform integer) at uniform whole-metre positions, i.e. 1-5 pieces, each
  40-120 km/h uniform in 10 km/h steps; the same limits in both directions;
* gradients: 0-4 cuts likewise, each piece level with probability 1/3, otherwise uniform in
  [-40, +40] permille rounded to 0.1 permille;
* dwell: uniform 10-40 s rounded to 0.5 s; return journey with probability 1/2;
* reserve: uniform 0.02-0.30 rounded to 0.001.

Vehicles (``make_vehicle``; journey j of kind k draws from ``default_rng([s, j, KIND_IDS[k]])``):

* ``vt642``: built-in, mass uniform 70-90 t;
* ``vt642-hybrid``: built-in as is (88 t diesel + 3 t);
* ``simple``: tests/conftest.py's ``simple_vehicle()`` as is (80 t, 90 kN, 600 kW, no regeneration);
* ``electric-friction`` / ``electric-regen-only``: built-in ``mireo-2`` with mass uniform 70-100 t
  (Davis A scaled with it), electric brake caps ``regen_force_max_n`` uniform 50-100 kN and
  ``regen_power_max_w`` uniform 0.3-1.2 MW, ``speed_max_m_s`` the class default 100 m/s (as the
  issue's vehicles had); the two differ only in ``friction_brake`` (same draws);
* ``battery-electric``: built-in ``mireo-plus-b`` as is;
* ``diesel-electric``: tests/electric_cases.py's ``diesel_electric()`` as is.

Run (the default n = 50, all 7 kinds: ~15 s on this 2-core machine with a warm JIT cache; a cold cache
adds ~2 min of compilation)::

    PYTHONPATH=src python bench/feasibility_probe.py [--seed 0] [--n 50] [--kinds vt642,simple]
        [--json probe.json] [--replay probe.json]

Progress goes to stderr, one line per vehicle kind; Ctrl-C prints what is done so far.
"""

import argparse
import dataclasses
import json
import re
import signal
import sys
import time
from collections import Counter

import numpy as np

import fastrail
from fastrail.track import KMH

KINDS = ("vt642", "vt642-hybrid", "simple", "electric-friction", "electric-regen-only", "battery-electric",
         "diesel-electric")
KIND_IDS = {k: i for i, k in enumerate(KINDS)}
SETTINGS = fastrail.SearchSettings(method="paper")
G = 9.81

OUTCOMES = ("optimised", "soc-carried", "missed-time", "soc-unbalanced", "refused-feasible", "refused-infeasible",
            "battery-unbalanced", "start-up-gradient", "vehicle-refused", "other")

# the reproduction case (VT642, 87.6 t; subsection 4 is the failing one)
REPRO = {
    "kind": "vt642", "vehicle": {"mass_kg": 87624.0}, "seed": None, "journey": "reproduction",
    "track": {"stations_m": [0, 5806, 11202, 15988, 17005, 22998],
              "limits_kmh": [[0, 388, 40], [388, 855, 60], [855, 3132, 40], [3132, 22998, 80]],
              "gradients_permille": [[3805, 17569, 11.7], [17569, 18615, -3.7], [18615, 22998, -14.9]],
              "dwell_s": 16.5, "return_journey": True},
    "reserve": 0.18,
}


# --- journeys ---------------------------------------------------------------------------------------

def _cuts(rng, length_m):
    """0-4 distinct whole-metre cut positions strictly inside (0, length_m)."""
    k = int(rng.integers(0, 5))
    cuts = sorted({int(c) for c in rng.integers(1, int(length_m), k)})
    return [0] + cuts + [int(length_m)]


def random_line(seed, j):
    """Line j of seed ``seed`` and its reserve, as a JSON-ready dict (distributions: module docstring)."""
    rng = np.random.default_rng([seed, j])
    n_st = int(rng.integers(2, 7))
    gaps = np.round(rng.uniform(400.0, 6000.0, n_st - 1))
    stations = [0] + [int(x) for x in np.cumsum(gaps)]
    edges = _cuts(rng, stations[-1])
    limits = [[a, b, int(rng.choice(np.arange(40, 121, 10)))] for a, b in zip(edges[:-1], edges[1:])]
    edges = _cuts(rng, stations[-1])
    grads = []
    for a, b in zip(edges[:-1], edges[1:]):
        g = 0.0 if rng.random() < 1.0 / 3.0 else round(float(rng.uniform(-40.0, 40.0)), 1)
        if g != 0.0:
            grads.append([a, b, g])
    dwell = round(float(rng.uniform(10.0, 40.0)) * 2.0) / 2.0
    ret = bool(rng.random() < 0.5)
    reserve = round(float(rng.uniform(0.02, 0.30)), 3)
    track = {"stations_m": stations, "limits_kmh": limits, "gradients_permille": grads, "dwell_s": dwell,
             "return_journey": ret}
    return track, reserve


def build_track(t):
    return fastrail.Track(stations_m=t["stations_m"],
                          speed_limits=[(a, b, v * KMH) for a, b, v in t["limits_kmh"]],
                          gradients=[(a, b, g / 1000.0) for a, b, g in t["gradients_permille"]],
                          dwell_s=t["dwell_s"], return_journey=t["return_journey"], name="probe")


def draw_vehicle(kind, seed, j):
    """The random parameters of kind ``kind`` for journey j (empty for the fixed vehicles)."""
    rng = np.random.default_rng([seed, j, KIND_IDS[kind]])
    if kind == "vt642":
        return {"mass_kg": round(float(rng.uniform(70e3, 90e3)))}
    if kind.startswith("electric-"):
        return {"mass_kg": round(float(rng.uniform(70e3, 100e3))),
                "regen_force_max_n": round(float(rng.uniform(50e3, 100e3))),
                "regen_power_max_w": round(float(rng.uniform(0.3e6, 1.2e6)))}
    return {}


def make_vehicle(kind, params):
    """The vehicle of ``kind`` with the drawn ``params`` (raises FastrailError if it refuses them)."""
    if kind == "vt642":
        return fastrail.load_vehicle("vt642").replace(**params)
    if kind == "vt642-hybrid":
        return fastrail.load_vehicle("vt642-hybrid")
    if kind == "simple":  # tests/conftest.py simple_vehicle()
        return fastrail.SimpleVehicle(mass_kg=80000.0, rot_factor=1.06, force_max_n=90000.0, power_max_w=600e3,
                                      brake_decel_m_s2=0.8, davis_a_n=1500.0, davis_b_n_s_m=30.0,
                                      davis_c_n_s2_m2=5.0, efficiency=0.85, regen_fraction=0.0, speed_max_m_s=40.0)
    if kind.startswith("electric-"):
        mireo = fastrail.load_vehicle("mireo-2")
        fields = {f.name: getattr(mireo, f.name) for f in dataclasses.fields(mireo)}
        fields.update(params, speed_max_m_s=100.0, friction_brake=kind == "electric-friction", name=kind,
                      davis_a_n=mireo.davis_a_n * params["mass_kg"] / mireo.mass_kg)
        return fastrail.ElectricVehicle(**fields)
    if kind == "battery-electric":
        return fastrail.load_vehicle("mireo-plus-b")
    if kind == "diesel-electric":  # tests/electric_cases.py diesel_electric()
        return fastrail.DieselElectricVehicle(
            mass_kg=100e3, rot_factor=1.06, force_max_n=150e3, power_max_w=1.0e6, efficiency=0.85,
            engine=fastrail.load_vehicle("vt642").engine, n_engines=2, generator_efficiency=0.95,
            brake_decel_m_s2=0.9, davis_a_n=1500.0, davis_b_n_s_m=30.0, davis_c_n_s2_m2=6.0, aux_power_w=30e3,
            speed_max_m_s=33.0)
    raise ValueError(f"unknown kind {kind!r}")


# --- one journey --------------------------------------------------------------------------------------

def message_class(msg):
    """The message with its subsection label and numbers replaced, to group refusals."""
    msg = re.sub(r"subsection \d+ \([^)]*\)", "subsection #", msg)
    return re.sub(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?", "#", msg)


def _refusal(rec, err, own, targets):
    msg = str(err)
    if "cannot be met" in msg:
        m = re.search(r"subsection (\d+)", msg)
        if m and own is not None:
            i = int(m.group(1))
            rec["subsection"], rec["target_s"], rec["own_time_optimal_s"] = i, targets[i], own[i]
            return "refused-feasible" if targets[i] >= own[i] else "refused-infeasible"
        return "other"
    if "cannot be balanced" in msg:
        return "battery-unbalanced"
    if "too steep for the vehicle to start on" in msg:
        return "start-up-gradient"
    return "other"


def run_journey(rec):
    """Optimise the journey of record ``rec`` and fill in its outcome (in place; returns it)."""
    t0 = time.perf_counter()
    rec.update(outcome=None, message="", exception="", subsection=None, target_s=None, own_time_optimal_s=None,
               max_time_miss_s=None, max_soc_miss=None)
    own = targets = None
    try:
        try:
            vehicle = make_vehicle(rec["kind"], rec["vehicle"])
        except fastrail.FastrailError as err:
            rec.update(outcome="vehicle-refused", message=str(err), exception=type(err).__name__)
            return rec
        track = build_track(rec["track"])
        timing = fastrail.time_optimal(vehicle.timing_vehicle(), track, method="paper")
        targets = [s.time_s * (1.0 + rec["reserve"]) for s in timing.sections]
        own = [s.time_s for s in fastrail.time_optimal(vehicle, track, method="paper").sections]
        opt = fastrail.optimise(vehicle, track, reserve=rec["reserve"], n_jobs=1, method="paper")
    except (fastrail.FastrailError, fastrail.SimulationError) as err:
        rec.update(outcome=_refusal(rec, err, own, targets), message=str(err), exception=type(err).__name__)
        return rec
    except Exception as err:  # noqa: BLE001 -- the probe records every failure
        rec.update(outcome="other", message=str(err), exception=type(err).__name__)
        return rec
    finally:
        rec["wall_s"] = round(time.perf_counter() - t0, 3)
    miss = max(abs(s.time_s - s.target_time_s) for s in opt.sections)
    rec["max_time_miss_s"] = miss
    rec["outcome"] = "optimised"
    if vehicle.hybrid_active:
        soc = max(abs(s.soc_end - s.soc_start) for s in opt.sections)
        rec["max_soc_miss"] = soc
        deficits = opt.settings.get("soc_deficits")
        start = vehicle.battery.soc_start
        if deficits and abs(opt.sections[-1].soc_end - start) <= SETTINGS.soc_tol and all(
                abs(s.soc_end - s.soc_start) <= SETTINGS.soc_tol or s.index in {d[0] for d in deficits}
                or abs(s.soc_end - start) <= SETTINGS.soc_tol for s in opt.sections):
            # the deficit rule (solve.sections.carry_deficits): carried, recovered, journey balanced
            rec["outcome"] = "soc-carried"
            rec["message"] = "deficits carried on subsections " + ", ".join(str(d[0]) for d in deficits)
        elif not soc <= SETTINGS.soc_tol:
            rec["outcome"] = "soc-unbalanced"
            worst = max(opt.sections, key=lambda s: abs(s.soc_end - s.soc_start))
            rec["message"] = f"subsection {worst.index}: SOC {worst.soc_start:.6f} -> {worst.soc_end:.6f}"
    if not miss <= SETTINGS.time_tol_s:
        rec["outcome"] = "missed-time"
        worst = max(opt.sections, key=lambda s: abs(s.time_s - s.target_time_s))
        rec.update(subsection=worst.index, target_s=worst.target_time_s, own_time_optimal_s=own[worst.index],
                   message=f"subsection {worst.index}: running time {worst.time_s:.3f} s for a target of "
                           f"{worst.target_time_s:.3f} s")
    return rec


# --- report -------------------------------------------------------------------------------------------

SHORT = {"soc-carried": "SOC deficit carried, journey balanced", "refused-infeasible": "target below own time-optimal", "battery-unbalanced": "battery cannot be balanced",
         "start-up-gradient": "start-up gradient", "soc-unbalanced": "SOC not balanced"}


def _other_cell(recs):
    parts = []
    for outcome in ("soc-carried", "refused-infeasible", "battery-unbalanced", "soc-unbalanced", "start-up-gradient"):
        k = sum(r["outcome"] == outcome for r in recs)
        if k:
            parts.append(f"{k} {SHORT[outcome]}")
    classes = Counter(message_class(r["message"]) for r in recs if r["outcome"] in ("vehicle-refused", "other"))
    for cls, k in classes.most_common():
        parts.append(f'{k} "{cls[:70]}"')
    return "; ".join(parts) or "-"


def table(records, n_target):
    kinds = [k for k in KINDS if any(r["kind"] == k for r in records)]
    head = f"{n_target} journeys each" if n_target else "journeys replayed"
    lines = [f"| vehicle ({head}) | optimised | refused: \"running time ... cannot be met\" "
             "(target >= own time-optimal) | other refusals |", "|---|---|---|---|"]
    tot = Counter()
    for k in kinds:
        recs = [r for r in records if r["kind"] == k]
        c = Counter(r["outcome"] for r in recs)
        tot.update(c)
        ok = f"{c['optimised']}" + (f" (+{c['missed-time']} that miss the time)" if c["missed-time"] else "")
        met = c["refused-feasible"] + c["refused-infeasible"]
        lines.append(f"| {k} ({len(recs)}) | {ok} | {met} ({c['refused-feasible']} feasible) | {_other_cell(recs)} |")
    lines.append("")
    n = sum(tot.values())
    lines.append(f"totals over {n} journeys: " + ", ".join(f"{o} {tot[o]}" for o in OUTCOMES if tot[o]))
    bad = tot["refused-feasible"] + tot["missed-time"] + tot["soc-unbalanced"] + tot["battery-unbalanced"]
    lines.append(f"feasible timetables refused or missed (refused-feasible + missed-time + soc-unbalanced + "
                 f"battery-unbalanced): {bad} of {n}")
    return "\n".join(lines)


def examples(records):
    """One example message per failure class."""
    seen = {}
    for r in records:
        if r["outcome"] == "optimised":
            continue
        key = (r["outcome"], message_class(r["message"]))
        seen.setdefault(key, r)
    out = []
    for (outcome, _), r in sorted(seen.items(), key=lambda kv: kv[0]):
        where = f"{r['kind']}, journey {r['journey']}"
        extra = ""
        if r.get("target_s") is not None:
            extra = f" [target {r['target_s']:.2f} s, own time-optimal {r['own_time_optimal_s']:.2f} s]"
        out.append(f"  {outcome:<19} ({where}): {r['exception'] + ': ' if r['exception'] else ''}{r['message']}"
                   f"{extra}")
    return "\n".join(out)


def describe(rec):
    out = f"{rec['outcome']}: {rec['message'] or 'every subsection met its running time'}"
    if rec.get("target_s") is not None:
        out += (f" (subsection {rec['subsection']}: target {rec['target_s']:.2f} s, own time-optimal "
                f"{rec['own_time_optimal_s']:.2f} s)")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0, help="seed of the journeys (default 0)")
    ap.add_argument("--n", type=int, default=50, help="journeys per vehicle kind (default 50)")
    ap.add_argument("--kinds", default=",".join(KINDS), help=f"comma-separated, of {', '.join(KINDS)}")
    ap.add_argument("--json", metavar="PATH", help="write the per-journey records here")
    ap.add_argument("--replay", metavar="PATH", help="re-run the non-optimised records of a --json file")
    args = ap.parse_args(argv)
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    unknown = [k for k in kinds if k not in KIND_IDS]
    if unknown:
        ap.error(f"unknown kinds {unknown}; allowed: {', '.join(KINDS)}")

    if args.replay:
        with open(args.replay) as fh:
            old = json.load(fh)
        todo = [r for r in old["records"] if r["outcome"] != "optimised" and r["kind"] in kinds]
        n_target = None
    else:
        todo = []
        for k in kinds:
            for j in range(args.n):
                track, reserve = random_line(args.seed, j)
                todo.append({"kind": k, "vehicle": draw_vehicle(k, args.seed, j), "seed": args.seed, "journey": j,
                             "track": track, "reserve": reserve})
        n_target = args.n

    signal.signal(signal.SIGINT, signal.default_int_handler)  # Ctrl-C / kill -INT even when started with &
    t_start = time.perf_counter()
    done, interrupted = [], False
    repro = None
    try:
        repro = run_journey(dict(REPRO))
        kind_t0 = time.perf_counter()
        for i, rec in enumerate(todo):
            done.append(run_journey(rec))
            last = i + 1 == len(todo) or todo[i + 1]["kind"] != rec["kind"]
            if last:
                recs = [r for r in done if r["kind"] == rec["kind"]]
                c = Counter(r["outcome"] for r in recs)
                print(f"[probe] {rec['kind']}: {len(recs)} journeys in {time.perf_counter() - kind_t0:.1f} s; "
                      + ", ".join(f"{o} {c[o]}" for o in OUTCOMES if c[o]), file=sys.stderr, flush=True)
                kind_t0 = time.perf_counter()
    except KeyboardInterrupt:
        interrupted = True
        print(f"\n[probe] interrupted: {len(done)} of {len(todo)} journeys done", file=sys.stderr, flush=True)
    wall = time.perf_counter() - t_start

    title = f"replay of {args.replay}" if args.replay else f"seed {args.seed}, n = {args.n} per kind"
    print(f"Feasibility probe (issue 18): {title}{' -- INTERRUPTED, partial' if interrupted else ''}\n")
    if done:
        print(table(done, n_target))
        print("\none example per failure class:")
        print(examples(done) or "  (none)")
    if repro is not None and repro.get("outcome"):
        print(f"\nreproduction case (vt642 87 624 kg, 6 stations, return, reserve 0.18): {describe(repro)}")
    print(f"\nwall time {wall:.1f} s ({len(done)} journeys{', interrupted' if interrupted else ''})")
    if args.json:
        out = {"seed": args.seed, "n": args.n, "kinds": kinds, "replay_of": args.replay, "interrupted": interrupted,
               "wall_s": round(wall, 1), "settings": dataclasses.asdict(SETTINGS), "reproduction": repro,
               "records": done}
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
        print(f"records written to {args.json}")
    return 130 if interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
