"""Reproduce the calibration of the built-in VT642: every independent datum before the one row it may use.

    python bench/calibrate.py            # all steps, prints the fitted values and the residuals
    python bench/calibrate.py --step b   # only step (b) on the data as shipped (re-run after a kernel change)
    python bench/calibrate.py --write    # also write the fitted values into src/fastrail/data/vt642.toml

Order (README "Calibration"; ranges and sources in docs/sources.md):
(a) the DB FBS tractive-effort curve (tests/data/fbs_db642_tractive_effort.csv) fixes what depends
    on traction, against the model's steady full-load effort (fastrail.studies.full_load_effort):
    a1. the full-load upshift speed from the positions of the FBS steps (51.5, 70.5, 88.5 km/h);
    a2. P_aux,c per engine, least squares on the relative residuals at 40-120 km/h, the points
        within 3 km/h of an FBS step (37, 52, 71, 89 km/h) excluded;
    a3. converter stall speed and lock-up speed ratio, least squares at 2-19 km/h (the model's first
        gear, up to 3 km/h below its 1-2 shift), accepted only if no value ends at its range bound
        (rule fixed before the fit: a value at the bound is set by the range, not by the data).
(time) dwell from the paper's own Table I and the built-up limit of the reconstructed speed-limit
    profile in 10 km/h steps, for 4709 s (both in maintalbahn.toml, only checked here);
(b) the time-optimal row (4709 s, 96.0 l) fixes ONE fuel knob: the fuel-map level (indicated
    efficiency of the Willans map), by bisection. The fuel-optimised, Hybrid 1 and Hybrid 2 rows
    are never used.
"""

import argparse
import dataclasses
import re
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, least_squares

import fastrail
from fastrail.studies.full_load_effort import full_load_effort_n
from fastrail.track import KMH

ROOT = Path(__file__).resolve().parents[1]
FBS_CSV = ROOT / "tests" / "data" / "fbs_db642_tractive_effort.csv"
TOML = ROOT / "src" / "fastrail" / "data" / "vt642.toml"
PAPER_TIME_S, PAPER_FUEL_L = 4709.0, 96.0
FBS_STEPS_KMH = (37.0, 52.0, 71.0, 89.0)       # gear changes of the FBS curve (a slope change at 37)
FBS_DROPS_KMH = (51.5, 70.5, 88.5)             # where the FBS effort drops (between the 1 km/h points)
EXCLUDE_KMH = 3.0                              # points this close to an FBS step are excluded
# ranges: docs/sources.md [3], [8] where stated; otherwise ours, said so there
RANGES = {
    "aux_const_w": (0.0, 40000.0),             # no source; 40 kW ~ the engine's idle capability
    "upshift_full_rpm": (1900.0, 2200.0),      # "up at 2100 rpm" [8]; 2200 rpm = end of the full-load curve
    "stall_speed_rpm": (1400.0, 1800.0),       # "engine ~1600 rpm in converter mode" [8]
    "lockup_speed_ratio": (0.80, 0.89),        # "lock-up at nu ~ 0.85" [3, 8]; TR reaches 1.0 at 0.89
    "indicated_efficiency": (0.30, 0.50),      # Willans map [8]: 0.44 gives ~205-212 g/kWh at full load
}


def fbs_curve():
    rows = [ln.split(",") for ln in FBS_CSV.read_text().splitlines() if ln[:1].isdigit()]
    return np.array([float(v) for v, _ in rows]), np.array([float(f) for _, f in rows])


def near_step(v_kmh):
    return np.any([np.abs(v_kmh - s) <= EXCLUDE_KMH for s in FBS_STEPS_KMH], axis=0)


def fit_points(v_kmh):
    """Locked-gear points used by a2 (and held within 3 % by tests/test_calibration.py)."""
    return (v_kmh >= 40.0) & (v_kmh <= 120.0) & ~near_step(v_kmh)


def with_values(veh, aux_const_w=None, upshift_full_rpm=None, stall_speed_rpm=None, lockup_speed_ratio=None,
                indicated_efficiency=None):
    eng, gb, cv = veh.engine, veh.gearbox, veh.converter
    if aux_const_w is not None:
        eng = dataclasses.replace(eng, aux_const_w=float(aux_const_w))
    if indicated_efficiency is not None:
        eng = dataclasses.replace(eng, indicated_efficiency=float(indicated_efficiency))
    if upshift_full_rpm is not None:
        gb = dataclasses.replace(gb, upshift_rpm=[gb.upshift_rpm[0], float(upshift_full_rpm)])
    if stall_speed_rpm is not None:
        cv = dataclasses.replace(cv, stall_speed_rpm=float(stall_speed_rpm))
    if lockup_speed_ratio is not None:
        cv = dataclasses.replace(cv, lockup_speed_ratio=float(lockup_speed_ratio))
    return veh.replace(engine=eng, gearbox=gb, converter=cv)


def shift_speeds_kmh(veh, upshift_full_rpm):
    """Speeds [km/h] of the full-load upshifts 2-3, 3-4, 4-5, 5-6 at ``upshift_full_rpm``."""
    w = upshift_full_rpm * 2.0 * np.pi / 60.0
    ratios = np.array(veh.gearbox.ratios[1:-1])
    return w * veh.wheel_radius_m / (veh.axle_ratio * ratios) / KMH


def rel_residuals(veh, v_kmh, f_n):
    model, _ = full_load_effort_n(veh, v_kmh * KMH)
    return model / f_n - 1.0


def step_a(veh):
    v, f = fbs_curve()
    lo, hi = RANGES["upshift_full_rpm"]
    # no hunting: every full-load upshift must land above the full-load downshift speed (1200 rpm)
    r = np.array(veh.gearbox.ratios)
    lo = max(lo, float(np.ceil(veh.gearbox.downshift_rpm[1] * np.max(r[:-1] / r[1:]) + 1.0)))
    # a1: the model's 3-4, 4-5, 5-6 upshifts against the FBS drops (2-3 against the slope change at 37)
    drops = np.array(FBS_DROPS_KMH)
    a1 = least_squares(lambda x: shift_speeds_kmh(veh, x[0])[1:] - drops, [veh.gearbox.upshift_rpm[1]],
                       bounds=([lo], [hi]))
    up, up_lo = round(float(a1.x[0]), 1), lo
    veh = with_values(veh, upshift_full_rpm=up)
    # a2: P_aux,c on the locked-gear points
    use = fit_points(v)
    lo, hi = RANGES["aux_const_w"]
    a2 = least_squares(lambda x: rel_residuals(with_values(veh, aux_const_w=x[0]), v[use], f[use]),
                       [veh.engine.aux_const_w], bounds=([lo], [hi]), x_scale=[1e4], diff_step=1e-3)
    aux = round(float(a2.x[0]))  # the values the TOML holds, so that --step b reproduces this run
    veh = with_values(veh, aux_const_w=aux)
    # a3: the converter on the first-gear points below the adhesion plateau of the FBS (2-19 km/h)
    conv = (v >= 2.0) & (v <= 19.0)
    (s_lo, s_hi), (l_lo, l_hi) = RANGES["stall_speed_rpm"], RANGES["lockup_speed_ratio"]

    def conv_res(x):
        return rel_residuals(with_values(veh, stall_speed_rpm=x[0], lockup_speed_ratio=x[1]), v[conv], f[conv])

    # the lock-up moves a discontinuity across the points: a coarse grid first, then the local fit
    grid = [(s, u) for s in np.linspace(s_lo, s_hi, 5) for u in np.linspace(l_lo, l_hi, 5)]
    start = min(grid, key=lambda x: float(np.sum(conv_res(x) ** 2)))
    a3 = least_squares(conv_res, start, bounds=([s_lo, l_lo], [s_hi, l_hi]), x_scale=[100.0, 0.01], diff_step=1e-3)
    assumed = (veh.converter.stall_speed_rpm, veh.converter.lockup_speed_ratio)
    # rule fixed before the fit: a value at its range bound is set by the range, not by the data (the
    # residual left is the model's structure); then the converter keeps its assumed values
    at_bound = [k for k, x in zip(("stall_speed_rpm", "lockup_speed_ratio"), a3.x)
                if min(abs(x - b) for b in RANGES[k]) <= 0.01 * (RANGES[k][1] - RANGES[k][0])]
    fitted = dict(upshift_full_rpm=up, aux_const_w=float(aux))
    if not at_bound:
        fitted.update(stall_speed_rpm=round(float(a3.x[0]), 1), lockup_speed_ratio=round(float(a3.x[1]), 4))
        veh = with_values(veh, stall_speed_rpm=fitted["stall_speed_rpm"], lockup_speed_ratio=fitted["lockup_speed_ratio"])
    info = dict(up=a1, up_lo=up_lo, aux=a2, conv=a3, conv_points=conv, use=use, at_bound=at_bound,
                conv_rms_assumed=float(np.sqrt(np.mean(conv_res(assumed) ** 2))))
    return veh, fitted, info


def print_residuals(veh, title):
    v, f = fbs_curve()
    model, gear = full_load_effort_n(veh, v * KMH)
    dev = 100.0 * (model / f - 1.0)
    print(title)
    print("  v[km/h]  FBS[kN]  model[kN]  gear   dev[%]  used")
    for vi, fi, mi, gi, di in zip(v, f, model, gear, dev):
        tag = "a2" if fit_points(np.array([vi]))[0] else ("a3" if 2.0 <= vi <= 19.0 else
                                                         ("step" if near_step(np.array([vi]))[0] else "-"))
        print(f"  {vi:7.0f}  {fi / 1e3:7.2f}  {mi / 1e3:9.2f}  {gi + 1:4d}  {di:+7.1f}  {tag}")
    use = fit_points(v)
    conv = (v >= 10.0) & (v <= 20.0)
    print(f"  40-120 km/h away from the steps ({use.sum()} points): {dev[use].min():+.1f} .. {dev[use].max():+.1f} %, "
          f"rms {np.sqrt(np.mean(dev[use] ** 2)):.1f} %")
    print(f"  converter range 10-20 km/h: {dev[conv].min():+.1f} .. {dev[conv].max():+.1f} %")
    for s in FBS_STEPS_KMH:
        w = np.abs(v - s) <= EXCLUDE_KMH
        print(f"  around the FBS step at {s:.0f} km/h (+-3): {dev[w].min():+.1f} .. {dev[w].max():+.1f} %")
    low = (v > 20.0) & (v < 40.0) & ~near_step(v)
    print(f"  20-40 km/h away from the steps: {dev[low].min():+.1f} .. {dev[low].max():+.1f} %")
    return dev


def with_town_limit(track, v_kmh):
    """The built-in profile with its 60 km/h built-up pieces set to ``v_kmh``."""
    def swap(pieces):
        return [(a, b, v_kmh * KMH if abs(v - 60 * KMH) < 1e-9 else v) for a, b, v in pieces]

    return dataclasses.replace(track, speed_limits=swap(track.speed_limits),
                               speed_limits_back=swap(track.speed_limits_back))


def full_load_bsfc_g_kwh(engine, rpm):
    """Brake-specific fuel consumption on the full-load curve at ``rpm`` (the Willans map of the model)."""
    w = rpm * 2.0 * np.pi / 60.0
    p = float(np.interp(rpm, engine.full_load_speed_rpm, engine.full_load_torque_nm)) * w
    fric = (engine.fmep_const_pa + engine.fmep_per_krpm_pa * rpm / 1000.0) * engine.displacement_m3 * rpm / 120.0
    return (p + fric) / (engine.indicated_efficiency * engine.fuel_lhv_j_kg) / p * 3.6e9


def step_time(veh, trk):
    print(f"time: dwell {trk.dwell_total_s():.0f} s over {len(trk.sections) - 1} stops (from Table I); built-up "
          f"limit of the shipped profile 60 km/h")
    for v in (50, 70):
        alt = fastrail.time_optimal(veh, with_town_limit(trk, v), method="paper")
        print(f"  built-up limit {v} km/h instead: {alt.time_s:.0f} s")
    light = veh.replace(mass_kg=72000.0)
    r72 = fastrail.time_optimal(light, trk, method="paper")
    eta72 = brentq(lambda e: fastrail.time_optimal(with_values(light, indicated_efficiency=e), trk, method="paper").fuel_l
                   - PAPER_FUEL_L, *RANGES["indicated_efficiency"], xtol=1e-4)
    e72 = with_values(light, indicated_efficiency=eta72).engine
    print(f"  mass 72 t instead of 88 t: {r72.time_s:.0f} s, {r72.fuel_l:.1f} l; 96.0 l would need indicated efficiency "
          f"{eta72:.3f}, {full_load_bsfc_g_kwh(e72, 1500.0):.0f}-{full_load_bsfc_g_kwh(e72, 2100.0):.0f} g/kWh at full load")
    r = fastrail.time_optimal(veh, trk, method="paper")
    print(f"  time-optimal: {r.time_s:.0f} s ({100 * (r.time_s / PAPER_TIME_S - 1):+.1f} % against {PAPER_TIME_S:.0f} s)"
          f", {r.fuel_l:.2f} l before (b)")
    return r


def step_b(veh, trk):
    """The fuel-map level for 96.0 l in the time-optimal run (bisection; clean to re-run)."""
    lo, hi = RANGES["indicated_efficiency"]
    eta = brentq(lambda e: fastrail.time_optimal(with_values(veh, indicated_efficiency=e), trk, method="paper").fuel_l - PAPER_FUEL_L,
                 lo, hi, xtol=1e-5)
    eta = round(eta, 4)
    veh = with_values(veh, indicated_efficiency=eta)
    r = fastrail.time_optimal(veh, trk, method="paper")
    print(f"(b) indicated efficiency {eta:.4f} (range {lo}-{hi}; fact sheet 0.44) -> time-optimal {r.time_s:.0f} s, "
          f"{r.fuel_l:.2f} l; full-load BSFC {full_load_bsfc_g_kwh(veh.engine, 1500.0):.0f} g/kWh at 1500 rpm, "
          f"{full_load_bsfc_g_kwh(veh.engine, 2100.0):.0f} g/kWh at 2100 rpm")
    return veh, eta


def write_toml(values):
    text = TOML.read_text()
    keys = {"aux_const_w": "aux_const_w", "stall_speed_rpm": "stall_speed_rpm",
            "lockup_speed_ratio": "lockup_speed_ratio", "indicated_efficiency": "indicated_efficiency"}
    for name, key in keys.items():
        if name in values:
            # the number only, padded to keep the comment column
            text, n = re.subn(rf"^({key}\s*=\s*)([0-9.eE+-]+)(\s*)",
                              lambda m: m.group(1) + f"{float(values[name])!r}".ljust(len(m.group(2) + m.group(3)) - 1)
                              + " ", text, count=1, flags=re.M)
            assert n == 1, key
    if "upshift_full_rpm" in values:
        text, n = re.subn(r"^(upshift_rpm\s*=\s*\[\s*[0-9.]+\s*,\s*)[0-9.]+", lambda m: f"{m.group(1)}"
                          f"{values['upshift_full_rpm']:.1f}", text, count=1, flags=re.M)
        assert n == 1, "upshift_rpm"
    TOML.write_text(text)
    print(f"written to {TOML}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", choices=["all", "b"], default="all", help="'b': only the fuel knob, on the data as shipped")
    ap.add_argument("--write", action="store_true", help="write the fitted values into src/fastrail/data/vt642.toml")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    veh = fastrail.load_vehicle(TOML)
    trk = fastrail.load_track("maintalbahn")
    values = {}
    if args.step == "all":
        print_residuals(veh, "tractive effort as shipped:")
        veh, fitted, fits = step_a(veh)
        values.update(fitted)
        print("(a) fitted to the FBS curve:")
        print(f"  a1 full-load upshift {fitted['upshift_full_rpm']:.1f} rpm (range {RANGES['upshift_full_rpm']}, "
              f"raised to >= {fits['up_lo']:.0f} rpm so that no upshift lands below the 1200 rpm downshift): "
              f"model upshifts 2-3 .. 5-6 at " + ", ".join(f"{x:.1f}" for x in shift_speeds_kmh(veh, fitted["upshift_full_rpm"]))
              + " km/h; FBS 37 (slope change), " + ", ".join(f"{x:.1f}" for x in FBS_DROPS_KMH))
        print(f"  a2 P_aux,c {fitted['aux_const_w']:.0f} W per engine (range {RANGES['aux_const_w']}), "
              f"{fits['use'].sum()} points, rms {100 * np.sqrt(np.mean(fits['aux'].fun ** 2)):.2f} %")
        x = fits["conv"].x
        print(f"  a3 converter, {fits['conv_points'].sum()} points 2-19 km/h: least squares gives stall speed {x[0]:.0f} rpm "
              f"(range {RANGES['stall_speed_rpm']}), lock-up ratio {x[1]:.3f} (range {RANGES['lockup_speed_ratio']}), "
              f"rms {100 * np.sqrt(np.mean(fits['conv'].fun ** 2)):.1f} % (assumed values: "
              f"{100 * fits['conv_rms_assumed']:.1f} %)")
        if fits["at_bound"]:
            print(f"     at the range bound: {', '.join(fits['at_bound'])} -> not identified by the FBS; the converter "
                  f"keeps its assumed values ({veh.converter.stall_speed_rpm:.0f} rpm, "
                  f"{veh.converter.lockup_speed_ratio:.3f})")
        print_residuals(veh, "tractive effort after (a):")
        step_time(veh, trk)
    veh, eta = step_b(veh, trk)
    values["indicated_efficiency"] = eta
    print("fitted values: " + ", ".join(f"{k} = {v:.6g}" for k, v in values.items()))
    if args.write:
        write_toml(values)
    print(f"bench/calibrate.py took {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
