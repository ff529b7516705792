"""Sensitivity sweeps: many whole-journey optimisations into one resumable HDF5 store.

A sweep is a vehicle, a line and a grid of parameter paths -> values (a cartesian product) or a list
of explicit cases. Each case is a whole journey: the time-optimal run and the fuel-optimised one
(Hybrid 1 or 2 for a hybrid). Cases run in batches on joblib workers: threads of this process by
default (the compiled kernels release the GIL, so a sweep pays no worker start and no kernel
loading), loky processes, or Dask for more than one machine; every finished case is written to the
store at once, so an interrupted sweep -- even a killed process -- loses nothing it had finished,
and ``resume`` skips what is done. One writer per store is enforced (a lock file beside it);
resuming a damaged store recovers every complete row or refuses, within seconds (see
:mod:`fastrail.io.sweep_store`).
"""

import dataclasses
import hashlib
import itertools
import json
import os
import signal
import sys
import threading
import time

import numpy as np

from .. import validation as val
from ..errors import FastrailError, InfeasibleError, SimulationError
from ..io.sweep_store import Store, plain, read_sweep
from ..solve.inputs import METHODS, SearchSettings, as_track, as_vehicle, check_reserve
from ..solve.journey import eco_fallback, reachable_targets, running_time_targets
from ..solve.sections import fastest_rows, idle_fuel_rate_kg_s, optimise_chunk
from ..vehicles.hybrid import HybridVehicle

SETTINGS_PATHS = ("reserve", "optimise_braking", "method")
TRACK_PATHS = ("track.dwell_s", "track.speed_limit_factor")


# --------------------------------------------------------------------------------------------
# parameter paths


def _fields(obj, prefix):
    """Every numeric leaf path of a (nested) vehicle dataclass, e.g. vehicle.engine.aux_const_w."""
    out = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        path = f"{prefix}.{f.name}"
        if dataclasses.is_dataclass(value):
            out.update(_fields(value, path))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[path] = value
    return out


def valid_paths(vehicle):
    """Parameter paths a sweep of ``vehicle`` accepts (flat aliases like vehicle.aux_const_w too)."""
    leaves = _fields(vehicle, "vehicle")
    if isinstance(vehicle, HybridVehicle):
        leaves["vehicle.mass_kg"] = vehicle.diesel.mass_kg  # the diesel part's mass
    aliases = {}
    for path in leaves:
        short = "vehicle." + path.rsplit(".", 1)[1]
        aliases.setdefault(short, []).append(path)
    unique = {a: p[0] for a, p in aliases.items() if len(p) == 1 and a not in leaves}
    paths = sorted(set(leaves) | set(unique) | set(SETTINGS_PATHS) | set(TRACK_PATHS))
    return paths, {**{p: p for p in leaves}, **unique}


def _set_path(obj, parts, value):
    if len(parts) == 1:
        return dataclasses.replace(obj, **{parts[0]: value})
    inner = getattr(obj, parts[0])
    return dataclasses.replace(obj, **{parts[0]: _set_path(inner, parts[1:], value)})


def _apply_vehicle(vehicle, path, value):
    parts = path.split(".")[1:]
    if isinstance(vehicle, HybridVehicle) and parts == ["mass_kg"]:
        parts = ["diesel", "mass_kg"]
    if parts[-1] == "n_units":
        value = int(value)
    return _set_path(vehicle, parts, value)


def _apply_track(track, path, value):
    if path == "track.dwell_s":
        return dataclasses.replace(track, dwell_s=value)
    # speed_limit_factor: every limit scaled (a speed-limit change study)
    scale = val.number("track.speed_limit_factor", value, 0.1, 3.0)
    return dataclasses.replace(
        track, speed_limits=[(a, b, v * scale) for a, b, v in track.speed_limits],
        speed_limits_back=[(a, b, v * scale) for a, b, v in track.speed_limits_back])


def expand_cases(grid):
    """A grid (dict of path -> values: cartesian product) or a list of case dicts -> list of dicts."""
    if isinstance(grid, dict):
        if not grid:
            raise FastrailError("grid is empty: give at least one parameter path with a list of values")
        keys = list(grid)
        lists = []
        for k in keys:
            values = grid[k]
            if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
                raise FastrailError(f"grid[{k!r}] must be a list of values, got {values!r}")
            values = list(values)
            if not values:
                raise FastrailError(f"grid[{k!r}] is an empty list")
            lists.append(values)
        return [dict(zip(keys, combo)) for combo in itertools.product(*lists)]
    if isinstance(grid, (list, tuple)):
        if not grid:
            raise FastrailError("grid is an empty list of cases")
        for i, case in enumerate(grid):
            if not isinstance(case, dict) or not case:
                raise FastrailError(f"case {i} must be a non-empty dict of parameter path -> value, got {case!r}")
        keys = sorted(set().union(*grid))
        for i, case in enumerate(grid):
            missing = set(keys) - set(case)
            if missing:
                raise FastrailError(f"case {i} lacks {', '.join(sorted(missing))}: every case needs every path")
        return [dict(c) for c in grid]
    raise FastrailError(f"grid must be a dict of path -> list or a list of cases, got {type(grid).__name__}")


def build_case(vehicle, track, case, base_settings, settings=None):
    """(vehicle, track, reserve, optimise_braking, settings) of one case; validates every value.

    ``settings`` (default ``SearchSettings()``) with the case's regime family (path ``method``)."""
    _, resolve = valid_paths(vehicle)
    reserve = base_settings["reserve"]
    braking = base_settings["optimise_braking"]
    settings = settings or SearchSettings()
    for path, value in case.items():
        if path == "reserve":
            reserve = check_reserve(value)
        elif path == "optimise_braking":
            if not isinstance(value, (bool, np.bool_)):
                raise FastrailError(f"optimise_braking must be true or false, got {value!r}")
            braking = bool(value)
        elif path == "method":
            settings = settings.choose(method=method_name(value))
        elif path in TRACK_PATHS:
            track = _apply_track(track, path, val.number(path, value))
        else:
            vehicle = _apply_vehicle(vehicle, resolve[path], val.number(path, value))
    if braking and not vehicle.can_optimise_braking:
        raise FastrailError("optimise_braking needs a hybrid vehicle with its M/G enabled or an electric vehicle "
                            "with regenerative braking")
    return vehicle, track, reserve, braking, settings


def method_name(value):
    """A ``method`` path value: a name of ``METHODS``, or its code in the store (its index there)."""
    if isinstance(value, str) and value in METHODS:
        return value
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)):
        if float(value) in range(len(METHODS)):
            return METHODS[int(value)]
    raise FastrailError(f"method must be one of {', '.join(map(repr, METHODS))} (or their codes in the store, "
                        f"0 to {len(METHODS) - 1}), got {value!r}")


def parameter_value(path, value):
    """A case's value of ``path`` as the store's float: a ``method`` as its index in ``METHODS``
    (0 = paper, 1 = eco), a flag as 0 or 1."""
    if path == "method":
        return float(METHODS.index(method_name(value)))
    return float(plain(value))


def _check_paths(vehicle, cases):
    paths, resolve = valid_paths(vehicle)
    for path in cases[0]:
        if path not in resolve and path not in SETTINGS_PATHS and path not in TRACK_PATHS:
            raise FastrailError(f"unknown parameter path {path!r}; valid paths: {', '.join(paths)}")


# --------------------------------------------------------------------------------------------
# one case


def _electric_summary(vehicle, track, reserve, braking, settings):
    """One case of an electric, battery-electric or diesel-electric vehicle, through the full journey
    path (their supply, SOC carried through the stops and energy split need it)."""
    from ..solve.api import optimise, time_optimal

    fastest = time_optimal(vehicle, track)
    opt = optimise(vehicle, track, reserve=reserve, n_jobs=1, settings=settings, optimise_braking=braking)
    fuel = opt.fuel_l if opt.fuel_l is not None else float("nan")
    cost_opt = opt.fuel_l if opt.fuel_l is not None else opt.energy_kwh
    cost_fast = fastest.fuel_l if fastest.fuel_l is not None else fastest.energy_kwh
    return {
        "fuel_l": fuel, "energy_kwh": opt.energy_kwh, "time_s": opt.time_s,
        "fuel_time_optimal_l": fastest.fuel_l if fastest.fuel_l is not None else float("nan"),
        "time_time_optimal_s": fastest.time_s, "saving_pct": 100.0 * (1.0 - cost_opt / cost_fast),
        "distance_m": track.journey_length_m,
        # fuel per subsection for the diesel-electric, energy [kWh] for the others (as fuel_l / energy_kwh)
        "section_fuel_l": [s.fuel_l if s.fuel_l is not None else s.energy_kwh for s in opt.sections],
        "section_time_s": [s.time_s for s in opt.sections],
        "section_p_va": [s.p_va for s in opt.sections],
        "section_x": [s.x for s in opt.sections],
        "section_q": [s.q for s in opt.sections],
    }


def journey_summary(vehicle, track, reserve, braking, settings):
    """Totals and per-subsection results of one case, without trajectories (the sweep's lean path)."""
    if vehicle.is_electric:
        return _electric_summary(vehicle, track, reserve, braking, settings)
    fastest = fastest_rows(vehicle, track, 1.0, settings.timing)  # as optimise's: the settings' braking
    if isinstance(vehicle, HybridVehicle):
        targets = running_time_targets(vehicle, track, reserve, settings=settings)  # the diesel's running times
    else:
        targets = reachable_targets(vehicle, track, [t * (1.0 + reserve) for t, _ in fastest], 1.0, settings)
    rows = optimise_chunk(vehicle, list(track.sections), targets, 1.0, braking, settings)
    if settings.method == "eco":
        rows, _ = eco_fallback(vehicle, track, targets, 1, 1.0, braking, settings, rows)  # as optimise's
    dwell = sum(s.dwell_after_s for s in track.sections)
    dwell_fuel = idle_fuel_rate_kg_s(vehicle) * dwell
    standing = vehicle.fastest_vehicle()
    fast_dwell_fuel = idle_fuel_rate_kg_s(standing) * dwell
    for sec, row in zip(track.sections, rows):
        if row.status != 0:
            raise InfeasibleError(f"subsection {sec.index} ({sec.origin} -> {sec.destination}): search status "
                                  f"{row.status} (time or SOC balance cannot be met)")
    simple = vehicle.cost_is_energy  # the simple and the tractive-effort vehicle (electric kinds: above)
    density = 1.0 if simple else vehicle.fuel_density_kg_l
    fuel = (sum(r.cost for r in rows) + dwell_fuel) / density
    fuel_fast = (sum(f for _, f in fastest) + fast_dwell_fuel) / density
    to_kwh = 1.0 / 3.6e6 if simple else 1.0  # the simple vehicle's "fuel" is energy [J]
    nan = float("nan")
    return {
        "fuel_l": nan if simple else fuel,  # not applicable: the simple vehicle's cost is energy
        "energy_kwh": fuel * to_kwh if simple else fuel * density * vehicle.engine.fuel_lhv_j_kg / 3.6e6,
        "time_s": sum(r.time_s for r in rows) + dwell,
        "fuel_time_optimal_l": nan if simple else fuel_fast,
        "time_time_optimal_s": sum(t for t, _ in fastest) + dwell,
        "saving_pct": 100.0 * (1.0 - fuel / fuel_fast),
        "distance_m": track.journey_length_m,
        "section_fuel_l": [r.cost / density for r in rows],
        "section_time_s": [r.time_s for r in rows],
        "section_p_va": [r.p_va for r in rows],
        "section_x": [r.x for r in rows],
        "section_q": [r.q for r in rows],
    }


def _run_batch(vehicle, track, batch, base, settings):
    """Worker: evaluate a batch of (case id, case); returns (id, summary or error text)."""
    out = []
    for cid, case in batch:
        try:
            v, t, reserve, braking, case_settings = build_case(vehicle, track, case, base, settings)
            out.append((cid, journey_summary(v, t, reserve, braking, case_settings), None))
        except (FastrailError, SimulationError) as exc:
            out.append((cid, None, str(exc)))
    return out
def _spec_json(vehicle, track, cases, base, settings):
    from ..solve.journey import to_json

    spec = {"vehicle": json.loads(to_json(vehicle)), "track": json.loads(to_json(track)),
            "paths": list(cases[0]), "cases": [[plain(c[p]) for p in cases[0]] for c in cases],
            "base": base, "settings": dataclasses.asdict(settings)}
    text = json.dumps(spec, sort_keys=True, default=plain)
    return text, hashlib.sha256(text.encode()).hexdigest()


# --------------------------------------------------------------------------------------------
# the sweep


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """What a sweep did: the store, how many cases ran now, were already done, and failed.

    Parameters
    ----------
    store : str
        The HDF5 store the rows were written to.
    total : int
        Cases in the sweep.
    ran : int
        Cases run (and finished) by this call.
    skipped : int
        Cases already in the store (resumed).
    failed : dict
        Case id -> error message of the cases that failed.
    wall_s : float
        Wall-clock time of the call [s].
    """

    store: str
    total: int
    ran: int
    skipped: int
    failed: dict
    wall_s: float

    def table(self):
        """The finished cases as a numpy structured array (:func:`read_sweep` of the store)."""
        return read_sweep(self.store)


def _batches(items, size):
    for i in range(0, len(items), size):
        yield items[i:i + size]


BACKENDS = ("threads", "loky", "dask")


def sweep(vehicle, track, grid, store="sweep.h5", n_jobs=2, backend="threads", resume=True, reserve=0.10,
          optimise_braking=False, settings=None, batch_size=None, progress=None, dask_scheduler=None,
          dask_local=None):
    """Run every case of ``grid`` (whole-journey optimisations) into the HDF5 ``store``.

    Parameters
    ----------
    vehicle, track : name, path or object
        The base vehicle and line.
    grid : dict or list
        Parameter path -> list of values (cartesian product), or a list of explicit cases. Paths:
        ``reserve``, ``optimise_braking``, ``method`` (``"eco"`` or ``"paper"``; stored as its index in
        ``solve.inputs.METHODS``: 0 = paper, 1 = eco), ``track.dwell_s``, ``track.speed_limit_factor`` and any
        numeric vehicle field, e.g. ``vehicle.mass_kg``, ``vehicle.engine.aux_const_w`` (or its
        unique short form ``vehicle.aux_const_w``), ``vehicle.battery.capacity_wh``.
    store : str
        The HDF5 file; rows are written as cases finish.
    n_jobs : int
        Workers (joblib): 1 to 4096, or -1 for one per CPU.
    backend : str
        "threads" (threads of this process: the kernels release the GIL, and nothing is started or
        loaded), "loky" (local processes, each importing fastrail and loading the kernels once per
        sweep) or "dask" (with ``dask_scheduler`` or ``dask_local``).
    resume : bool
        Continue an existing store of the same sweep, skipping finished cases.
    reserve, optimise_braking : float, bool
        Defaults for cases whose paths do not set them (reserve as a fraction [-]).
    settings : SearchSettings, optional
        Tolerances and regime family of the searches (default ``SearchSettings()``: the eco family;
        ``SearchSettings(method="paper")`` for the paper's).
    batch_size : int, optional
        Cases per worker task (default: chosen from the case and worker counts).
    progress : bool or None
        Progress bar on stderr; None shows it only on a terminal.
    dask_scheduler : str, optional
        Address of a running Dask scheduler (backend "dask").
    dask_local : int, optional
        Worker count of a Dask LocalCluster started and stopped here (backend "dask").
    """
    vehicle, track = as_vehicle(vehicle), as_track(track)
    settings = settings or SearchSettings()
    base = {"reserve": check_reserve(reserve), "optimise_braking": bool(optimise_braking)}
    cases = expand_cases(grid)
    _check_paths(vehicle, cases)
    # every value validated before any work starts; an error names its case
    for i, case in enumerate(cases):
        try:
            build_case(vehicle, track, case, base, settings)
        except FastrailError as exc:
            raise FastrailError(f"case {i} {case}: {exc}") from None
    if backend not in BACKENDS:
        raise FastrailError(f"backend must be one of {', '.join(map(repr, BACKENDS))}, got {backend!r}")
    n_jobs = val.jobs("n_jobs", n_jobs, 4096)
    spec_text, spec_hash = _spec_json(vehicle, track, cases, base, settings)
    with _TerminateCleanly():
        return _run(vehicle, track, cases, base, settings, store, spec_text, spec_hash, n_jobs, backend, resume,
                    batch_size, progress, dask_scheduler, dask_local)


def _run(vehicle, track, cases, base, settings, store, spec_text, spec_hash, n_jobs, backend, resume, batch_size,
         progress, dask_scheduler, dask_local):
    from tqdm import tqdm

    st = Store(store, spec_text, spec_hash, cases, len(track.sections), resume)
    todo = [(i, c) for i, c in enumerate(cases) if i not in st.done]
    skipped = len(cases) - len(todo)
    workers = (os.cpu_count() or 1) if n_jobs == -1 else n_jobs
    size = batch_size or max(1, min(16, len(todo) // (4 * workers) or 1))
    failed = {}
    t0 = time.perf_counter()
    client = cluster = None
    # count, rate and ETA on stderr; progress=None: only on a terminal (no bar lines in a log file)
    bar = tqdm(total=len(cases), initial=skipped, unit="case", file=sys.stderr, mininterval=0.2, dynamic_ncols=True,
               disable=None if progress is None else not progress)
    try:
        from joblib import Parallel, delayed, parallel_config

        if backend == "dask":
            client, cluster = _dask_client(dask_scheduler, dask_local)
        params = {i: [parameter_value(p, c[p]) for p in cases[0]] for i, c in todo}
        ctx = parallel_config(backend={"threads": "threading"}.get(backend, backend))
        with ctx:
            runner = Parallel(n_jobs=n_jobs, return_as="generator_unordered")
            jobs = (delayed(_run_batch)(vehicle, track, b, base, settings) for b in _batches(todo, size))
            for out in runner(jobs):
                rows = []
                for cid, summary, err in out:
                    if err is None:
                        rows.append((cid, params[cid], summary))
                    else:
                        failed[cid] = err
                st.append(rows)
                bar.update(len(out))
    finally:
        bar.close()
        st.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    return SweepResult(store=os.fspath(store), total=len(cases), ran=len(todo) - len(failed), skipped=skipped,
                       failed=failed, wall_s=time.perf_counter() - t0)


class _TerminateCleanly:
    """SIGTERM (a scheduler's stop, ``kill``) as SystemExit while a sweep runs, so that the store is
    closed, a recovery's temporary file removed and the writer lock released (SIGKILL needs none of it:
    the lock dies with the process and the next resume removes the temporary file). Only in the main
    thread, and only where no handler of the caller's own is installed."""

    def __enter__(self):
        self.old = None
        main = threading.current_thread() is threading.main_thread()
        if main and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
            self.old = signal.signal(signal.SIGTERM, self._exit)
        return self

    @staticmethod
    def _exit(signum, frame):
        raise SystemExit(128 + signum)

    def __exit__(self, *exc):
        if self.old is not None:
            signal.signal(signal.SIGTERM, self.old)
        return False


def _dask_client(address, n_local):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise FastrailError('backend="dask" needs dask.distributed: pip install "fastrail[dask]"') from None
    if address and n_local:
        raise FastrailError("give either dask_scheduler (an address) or dask_local (a worker count), not both")
    if address:
        return Client(address), None
    n = val.integer("dask_local", n_local or 2, 1, 1024)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                           processes=True)
    return Client(cluster), cluster


def load_spec(path):
    """A sweep spec TOML: top-level vehicle, track, optional reserve / optimise_braking / method ("eco", the
    default, or "paper"), [grid]."""
    from ..io.toml import load_toml

    doc = load_toml(path)
    val.known_keys(str(path), doc, {"vehicle", "track", "reserve", "optimise_braking", "method", "grid", "store",
                                    "description"})
    for key in ("vehicle", "track", "grid"):
        if key not in doc:
            raise FastrailError(f"{path}: {key} is missing")
    if not isinstance(doc["grid"], dict):
        raise FastrailError(f"{path}: [grid] must be a table of parameter path -> list of values")
    base = os.path.dirname(os.path.abspath(path))

    def resolve(x):
        return os.path.join(base, x) if (x.endswith(".toml") and not os.path.isabs(x)) else x

    return {"vehicle": resolve(doc["vehicle"]), "track": resolve(doc["track"]),
            "reserve": doc.get("reserve", 0.10), "optimise_braking": doc.get("optimise_braking", False),
            "grid": doc["grid"], "store": doc.get("store"),
            "method": None if doc.get("method") is None else method_name(doc["method"])}


