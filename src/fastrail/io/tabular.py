"""Trajectories as tables: columns with their units in the names, CSV (no pandas needed) and data frames.

A trajectory is recorded per step (``fastrail.Trajectory``: the state at each step start and the
forces and rates over the step) plus the arrival (``t_end_s``, ``s_end_m``). The raw table has
one row per step. Resampled on time (``step_s``) or distance (``step_m``), the rows fall on
0, step, 2 step, ... and the arrival: time, position and speed are interpolated linearly
between the recorded points (step starts and the arrival, where the speed is the last step's
end speed); every per-step quantity (acceleration, forces, rates, gear, regime, mode, SOC, ...) is
the value of the step the sample falls in (a sample at a step start takes that step; the
arrival takes the last step). A journey's table stacks its sections; ``journey_time_s`` counts
the dwell at the stops (no rows are written while standing), ``journey_position_m`` the
distance run so far.
"""

import csv
import math
import os

import numpy as np

from ..kernels.codes import REGIME_NAMES
from ..errors import FastrailError
from . import documents

# trajectory field -> column name (units in the names)
COLUMNS = {
    "t_s": "time_s", "s_m": "position_m", "v_m_s": "speed_m_s", "a_m_s2": "acceleration_m_s2",
    "gear": "gear", "regime": "regime", "engine_speed_rad_s": "engine_speed_rad_s",
    "engine_torque_nm": "engine_torque_nm", "fuel_rate": None,  # fuel_rate_kg_s or energy_rate_w
    "traction_force_n": "traction_force_n", "braking_force_n": "braking_force_n", "dt_s": "step_s",
    "resistance_force_n": "resistance_force_n", "gradient_force_n": "gradient_force_n",
    "soc": "soc", "mode": "mode", "mg_power_w": "mg_power_w", "mg_electric_power_w": "mg_electric_power_w",
    "dc_power_w": "dc_power_w", "battery_power_w": "battery_power_w", "battery_current_a": "battery_current_a",
    "chemical_power_w": "chemical_power_w", "supply_power_w": "supply_power_w",
    "electric_brake_force_n": "electric_brake_force_n",
}
_INTERPOLATED = ("t_s", "s_m", "v_m_s")
_BASE = ("t_s", "s_m", "v_m_s", "a_m_s2", "gear", "regime", "engine_speed_rad_s", "engine_torque_nm", "fuel_rate",
         "traction_force_n", "braking_force_n", "dt_s", "resistance_force_n", "gradient_force_n")


def _check_steps(step_s, step_m):
    if step_s is not None and step_m is not None:
        raise FastrailError("give step_s or step_m, not both")
    for name, unit, step in (("step_s", "s", step_s), ("step_m", "m", step_m)):
        if step is not None:
            if isinstance(step, bool) or not isinstance(step, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(step) or step <= 0.0:
                raise FastrailError(f"{name} must be a number > 0 [{unit}], got {step!r}")
    return step_s, step_m


def section_columns(section, step_s=None, step_m=None):
    """{column name: numpy array} of one section's trajectory (raw steps, or resampled)."""
    _check_steps(step_s, step_m)
    traj = section.trajectory
    if traj is None:
        raise FastrailError(f"section {section.index} has no trajectory to tabulate")
    names = list(_BASE) + traj.optional_fields()
    rate = "fuel_rate_kg_s" if section.fuel_density_kg_l is not None else "energy_rate_w"
    n = len(traj)
    if n == 0:
        raise FastrailError(f"section {section.index} has an empty trajectory")
    if step_s is None and step_m is None:
        cols = {(COLUMNS[f] or rate): np.asarray(getattr(traj, f)) for f in names}
    else:
        v_end = max(0.0, float(traj.v_m_s[-1] + traj.a_m_s2[-1] * traj.dt_s[-1]))
        knots = {"t_s": np.append(traj.t_s, traj.t_end_s), "s_m": np.append(traj.s_m, traj.s_end_m),
                 "v_m_s": np.append(traj.v_m_s, v_end)}
        axis = knots["t_s"] if step_s is not None else knots["s_m"]
        step = step_s if step_s is not None else step_m
        end = float(axis[-1])
        grid = np.arange(int(math.floor(end / step + 1e-9)) + 1, dtype=np.float64) * step
        grid = grid[grid < end - 1e-9 * max(1.0, end)]
        grid = np.append(grid, end)
        k = np.clip(np.searchsorted(axis, grid, side="right") - 1, 0, n - 1)
        width = axis[k + 1] - axis[k]
        frac = np.where(width > 0.0, (grid - axis[k]) / np.where(width > 0.0, width, 1.0), 0.0)
        frac = np.clip(frac, 0.0, 1.0)
        cols = {}
        for f in names:
            if f == "dt_s":
                continue
            if f in _INTERPOLATED:
                x = knots[f]
                cols[COLUMNS[f]] = x[k] + frac * (x[k + 1] - x[k])
            else:
                cols[COLUMNS[f] or rate] = np.asarray(getattr(traj, f))[k]
        key = "time_s" if step_s is not None else "position_m"
        cols[key] = grid  # exactly on the grid, not a rounding of it
    cols["regime_name"] = np.array([REGIME_NAMES.get(int(r), str(int(r))) for r in cols["regime"]], dtype=object)
    return cols


def journey_columns(journey, step_s=None, step_m=None):
    """{column name: numpy array} of every section of a journey, stacked, with journey time and
    distance."""
    _check_steps(step_s, step_m)
    parts = []
    t0 = s0 = 0.0
    for sec, dwell in zip(journey.sections, list(journey.dwell_s) + [0.0] * len(journey.sections)):
        cols = section_columns(sec, step_s, step_m)
        n = cols["time_s"].size
        head = {"section": np.full(n, sec.index, dtype=np.int64),
                "journey_time_s": t0 + cols["time_s"], "journey_position_m": s0 + cols["position_m"]}
        parts.append({**head, **cols})
        t0 += sec.time_s + dwell
        s0 += sec.distance_m
    if not parts:
        raise FastrailError("the journey has no sections to tabulate")
    names = list(parts[0])
    for p in parts[1:]:
        names += [c for c in p if c not in names]
    out = {}
    for c in names:
        pieces = []
        for p in parts:
            if c in p:
                pieces.append(p[c])
            else:
                n = p["time_s"].size
                pieces.append(np.full(n, np.nan))
        out[c] = np.concatenate(pieces)
    return out


def write_csv(columns, path):
    """Write {column: array} as CSV (header row, then one row per sample; floats round-trip exactly)."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise FastrailError(f"cannot write {path}: the folder {folder} does not exist")
    names = list(columns)
    arrays = [columns[c] for c in names]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for i in range(len(arrays[0]) if arrays else 0):
            w.writerow([_cell(a[i]) for a in arrays])


def _cell(x):
    if isinstance(x, (np.integer, int)) and not isinstance(x, bool):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return repr(float(x))
    return x


def _columns(result, step_s, step_m):
    if hasattr(result, "sections"):
        return journey_columns(result, step_s, step_m)
    return section_columns(result, step_s, step_m)


def result_to_frame(result, step_s=None, step_m=None):
    """A pandas DataFrame of a JourneyResult's or SectionResult's trajectories (raw steps by default)."""
    pd = documents.need_pandas()
    return pd.DataFrame(_columns(result, step_s, step_m))


def result_to_csv(result, path, step_s=None, step_m=None):
    """Write a JourneyResult's or SectionResult's trajectories as CSV (every 1 s by default)."""
    if step_s is None and step_m is None:
        step_s = 1.0
    write_csv(_columns(result, step_s, step_m), path)


def read_csv(path):
    """{column: numpy array} of a CSV written by :func:`write_csv` (numbers as float, ``regime_name``
    as str)."""
    with open(os.fspath(path), newline="") as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    out = {}
    for j, name in enumerate(head):
        vals = [r[j] for r in body]
        out[name] = np.array(vals, dtype=object) if name == "regime_name" else np.array(vals, dtype=np.float64)
    return out
