"""Sensitivity sweeps: many whole-journey optimisations into one resumable HDF5 store.

A sweep is a vehicle, a line and a grid of parameter paths -> values (a cartesian product) or a list
of explicit cases. Each case is a whole journey: the time-optimal run and the fuel-optimised one
(Hybrid 1 or 2 for a hybrid). Cases run in batches on joblib workers (loky, or Dask for more than
one machine); every finished case is written to the store at once, so an interrupted sweep -- even
a killed process -- loses nothing it had finished, and ``resume`` skips what is done. One writer per
store is enforced (a lock file beside it); resuming a damaged store recovers every complete row or
refuses, within seconds (see :class:`_Store`).
"""

import dataclasses
import hashlib
import io
import itertools
import json
import os
import signal
import socket
import sys
import threading
import time

import numpy as np

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: the lock falls back to an exclusive create
    fcntl = None

from .. import validation as val
from ..errors import FastrailError, InfeasibleError, SimulationError, path_error
from ..solve.inputs import SearchSettings, as_track, as_vehicle, check_reserve
from ..solve.journey import reachable_targets, running_time_targets
from ..solve.sections import fastest_rows, idle_fuel_rate_kg_s, optimise_chunk
from ..vehicles.conventional import SimpleVehicle
from ..vehicles.hybrid import HybridVehicle

_FORMAT = "fastrail-sweep"
SETTINGS_PATHS = ("reserve", "optimise_braking")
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


def build_case(vehicle, track, case, base_settings):
    """(vehicle, track, reserve, optimise_braking) of one case; validates every value."""
    _, resolve = valid_paths(vehicle)
    reserve = base_settings["reserve"]
    braking = base_settings["optimise_braking"]
    for path, value in case.items():
        if path == "reserve":
            reserve = check_reserve(value)
        elif path == "optimise_braking":
            if not isinstance(value, (bool, np.bool_)):
                raise FastrailError(f"optimise_braking must be true or false, got {value!r}")
            braking = bool(value)
        elif path in TRACK_PATHS:
            track = _apply_track(track, path, val.number(path, value))
        else:
            vehicle = _apply_vehicle(vehicle, resolve[path], val.number(path, value))
    if braking and not vehicle.can_optimise_braking:
        raise FastrailError("optimise_braking needs a hybrid vehicle with its M/G enabled or an electric vehicle "
                            "with regenerative braking")
    return vehicle, track, reserve, braking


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
    fastest = fastest_rows(vehicle, track)
    if isinstance(vehicle, HybridVehicle):
        targets = running_time_targets(vehicle, track, reserve, settings=settings)  # the diesel's running times
    else:
        targets = reachable_targets(vehicle, track, [t * (1.0 + reserve) for t, _ in fastest], 1.0, settings)
    rows = optimise_chunk(vehicle, list(track.sections), targets, 1.0, braking, settings)
    dwell = sum(s.dwell_after_s for s in track.sections)
    dwell_fuel = idle_fuel_rate_kg_s(vehicle) * dwell
    standing = vehicle.fastest_vehicle()
    fast_dwell_fuel = idle_fuel_rate_kg_s(standing) * dwell
    for sec, row in zip(track.sections, rows):
        if row[1] != 0:
            raise InfeasibleError(f"subsection {sec.index} ({sec.origin} -> {sec.destination}): search status "
                                  f"{row[1]} (time or SOC balance cannot be met)")
    simple = isinstance(vehicle, SimpleVehicle)
    density = 1.0 if simple else vehicle.fuel_density_kg_l
    fuel = (sum(r[7] for r in rows) + dwell_fuel) / density
    fuel_fast = (sum(f for _, f in fastest) + fast_dwell_fuel) / density
    to_kwh = 1.0 / 3.6e6 if simple else 1.0  # the simple vehicle's "fuel" is energy [J]
    nan = float("nan")
    return {
        "fuel_l": nan if simple else fuel,  # not applicable: the simple vehicle's cost is energy
        "energy_kwh": fuel * to_kwh if simple else fuel * density * vehicle.engine.fuel_lhv_j_kg / 3.6e6,
        "time_s": sum(r[6] for r in rows) + dwell,
        "fuel_time_optimal_l": nan if simple else fuel_fast,
        "time_time_optimal_s": sum(t for t, _ in fastest) + dwell,
        "saving_pct": 100.0 * (1.0 - fuel / fuel_fast),
        "distance_m": track.journey_length_m,
        "section_fuel_l": [r[7] / density for r in rows],
        "section_time_s": [r[6] for r in rows],
        "section_p_va": [r[2] for r in rows],
        "section_x": [r[4] for r in rows],
        "section_q": [r[5] for r in rows],
    }


def _run_batch(vehicle, track, batch, base, settings):
    """Worker: evaluate a batch of (case id, case); returns (id, summary or error text)."""
    out = []
    for cid, case in batch:
        try:
            v, t, reserve, braking = build_case(vehicle, track, case, base)
            out.append((cid, journey_summary(v, t, reserve, braking, settings), None))
        except (FastrailError, SimulationError) as exc:
            out.append((cid, None, str(exc)))
    return out


# --------------------------------------------------------------------------------------------
# the store

SUMMARY_COLUMNS = ("fuel_l", "energy_kwh", "time_s", "fuel_time_optimal_l", "time_time_optimal_s", "saving_pct",
                   "distance_m")
SECTION_COLUMNS = ("section_fuel_l", "section_time_s", "section_p_va", "section_x", "section_q")
_UNITS = {"fuel_l": "l", "energy_kwh": "kWh", "time_s": "s", "fuel_time_optimal_l": "l",
          "time_time_optimal_s": "s", "saving_pct": "%", "distance_m": "m", "section_fuel_l": "l",
          "section_time_s": "s", "section_p_va": "1", "section_x": "1", "section_q": "1"}


def _spec_json(vehicle, track, cases, base, settings):
    from ..solve.journey import to_json

    spec = {"vehicle": json.loads(to_json(vehicle)), "track": json.loads(to_json(track)),
            "paths": list(cases[0]), "cases": [[_plain(c[p]) for p in cases[0]] for c in cases],
            "base": base, "settings": dataclasses.asdict(settings)}
    text = json.dumps(spec, sort_keys=True, default=_plain)
    return text, hashlib.sha256(text.encode()).hexdigest()


def _plain(x):
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return x


_FORMAT_VERSION = 2  # 1: one dataset per column (read, and rebuilt on resume); 2: one ``rows`` dataset
_ATTRS = ("format", "spec", "spec_hash", "paths", "n_cases")


# one writer per store


class _WriterLock:
    """The store's writer lock: ``<store>.lock`` beside it, held (``flock``) for the whole sweep.

    The kernel drops a flock when its holder dies, however it dies, so a lock file a killed sweep left
    behind is stale by construction and the next writer takes it over; a live holder is refused at
    once, named by the pid, host and start time it wrote into the file. Without ``fcntl`` (Windows) the
    file is created exclusively and a stale one is proved by its pid being gone on this host.
    """

    def __init__(self, store):
        self.store, self.path, self.fd = store, store + ".lock", None

    def acquire(self):
        deadline = time.monotonic() + 0.25  # a reader's probe (_live_writer) holds it for microseconds
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | (0 if fcntl else os.O_EXCL), 0o644)
            except FileExistsError:  # no fcntl: an exclusive create lost
                if not _stale(self.path):
                    raise FastrailError(self._refusal()) from None
                _unlink(self.path)
                continue
            except OSError as exc:
                raise path_error("write", self.store, exc) from None
            if fcntl:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    os.close(fd)
                    if time.monotonic() > deadline:
                        raise FastrailError(self._refusal()) from None
                    time.sleep(0.02)
                    continue
                # its last holder may have unlinked the name between our open and our lock
                try:
                    same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
                except FileNotFoundError:
                    same = False
                if not same:
                    os.close(fd)
                    continue
            os.ftruncate(fd, 0)
            os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                     "started": time.strftime("%Y-%m-%d %H:%M:%S")}).encode())
            self.fd = fd
            return self

    def _refusal(self):
        return (f"{self.store} is being written by another sweep ({_owner(self.path)}): one writer per store -- "
                "wait for it to finish, stop it, or use another store")

    def release(self):
        if self.fd is not None:
            _unlink(self.path)  # while still holding it: a waiting writer then sees a new file
            os.close(self.fd)
            self.fd = None


def _owner(lock_path):
    try:
        with open(lock_path) as fh:
            info = json.load(fh)
        return f"pid {info['pid']} on {info['host']}, started {info['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "another process"


def _stale(lock_path):
    """No fcntl: a lock file is stale when its pid is gone on this host."""
    try:
        with open(lock_path) as fh:
            info = json.load(fh)
        if info["host"] != socket.gethostname():
            return False
        os.kill(int(info["pid"]), 0)
        return False
    except ProcessLookupError:
        return True
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _live_writer(store):
    """The live writer of ``store`` ("pid N on HOST, started T"), or None."""
    lock_path = store + ".lock"
    if not fcntl:
        return _owner(lock_path) if os.path.exists(lock_path) and not _stale(lock_path) else None
    try:
        fd = os.open(lock_path, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        return None
    except OSError:
        return _owner(lock_path)
    finally:
        os.close(fd)  # drops the probe's shared lock too


def _unlink(path):
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


# reading a store that may be damaged, without HDF5's retry loops


def _lookup3(data):
    """Bob Jenkins' lookup3 ``hashlittle`` (initval 0): the checksum of HDF5's metadata."""
    m = 0xFFFFFFFF

    def rot(x, k):
        return ((x << k) | (x >> (32 - k))) & m

    def add(v, block):
        return [(x + int.from_bytes(block[4 * j:4 * j + 4], "little")) & m for j, x in enumerate(v)]

    n = len(data)
    v = [(0xDEADBEEF + n) & m] * 3  # a, b, c
    i = 0
    while n - i > 12:
        v = add(v, data[i:i + 12])
        for x, y, z, k in ((0, 2, 1, 4), (1, 0, 2, 6), (2, 1, 0, 8), (0, 2, 1, 16), (1, 0, 2, 19), (2, 1, 0, 4)):
            v[x] = ((v[x] - v[y]) & m) ^ rot(v[y], k)  # mix: a -= c; a ^= rot(c, 4); c += b; ...
            v[y] = (v[y] + v[z]) & m
        i += 12
    if i == n:
        return v[2]
    v = add(v, data[i:] + bytes(12 - (n - i)))
    for x, y, k in ((2, 1, 14), (0, 2, 11), (1, 0, 25), (2, 1, 16), (0, 2, 4), (1, 0, 14), (2, 1, 24)):
        v[x] = ((v[x] ^ v[y]) - rot(v[y], k)) & m  # final: c ^= b; c -= rot(b, 14); ...
    return v[2]


class _FileView(io.RawIOBase):
    """A read-only view of an HDF5 file as a killed writer left it, for HDF5's non-SWMR reader.

    A SWMR reader retries a metadata read that fails its checksum with a doubling sleep -- for ever,
    in effect, on a truncated file. The non-SWMR reader tries once, but refuses a file whose superblock
    still says "open for writing" (a killed SWMR writer's) or that ends before the end its superblock
    records (truncated). This view clears those flags (fixing the superblock's checksum, as ``h5clear``
    does) and reports the recorded end; a read past the real end fails, so whatever lay there reads
    as an error, never as zeros.
    """

    def __init__(self, path):
        super().__init__()
        self.fh = open(path, "rb")
        self.size = os.fstat(self.fh.fileno()).st_size
        # end: the size HDF5 is told; eoa: the end the superblock records
        self.end = self.eoa = self.size
        self.head, self.flags, self.pos = b"", 0, 0
        sb = bytearray(self.fh.read(64))
        if len(sb) >= 12 and sb[:8] == b"\x89HDF\r\n\x1a\n" and sb[8] in (2, 3):
            o = sb[9]
            n = 16 + 4 * o  # version 2/3 superblock: 12 bytes, 4 addresses, checksum
            if len(sb) >= n and int.from_bytes(sb[n - 4:n], "little") == _lookup3(bytes(sb[:n - 4])):
                self.flags = sb[11]
                self.eoa = int.from_bytes(sb[12 + 2 * o:12 + 3 * o], "little")
                self.end = max(self.size, self.eoa)
                sb[11] = 0
                sb[n - 4:n] = _lookup3(bytes(sb[:n - 4])).to_bytes(4, "little")
                self.head = bytes(sb[:n])

    def readable(self):
        return True

    def seekable(self):
        return True

    def seek(self, offset, whence=0):
        self.pos = offset if whence == 0 else self.pos + offset if whence == 1 else self.end + offset
        return self.pos

    def tell(self):
        return self.pos

    def readinto(self, buf):
        n = len(buf)
        if self.pos + n > self.size:
            raise OSError(f"read of {n} bytes at {self.pos} beyond the end of the file ({self.size} bytes)")
        mv = memoryview(buf)
        self.fh.seek(self.pos)
        got = self.fh.readinto(mv)
        if got != n:
            raise OSError(f"short read at {self.pos}")
        if self.pos < len(self.head):
            k = min(len(self.head) - self.pos, n)
            mv[:k] = self.head[self.pos:self.pos + k]
        self.pos += n
        return n

    def close(self):
        self.fh.close()
        super().close()


def _damaged(path, why):
    return FastrailError(f"{path} is not a readable fastrail sweep store ({why}); it is left as it is -- move it "
                         "away or use another store")


def _attrs(f):
    """The store's attributes that are there, strings as str (fixed-length ones read as bytes)."""
    out = {k: f.attrs[k] for k in _ATTRS if k in f.attrs}
    return {k: v.decode() if isinstance(v, bytes) else v for k, v in out.items()}


def _row_dtype(n_paths, n_sections):
    """One row of the store: a case's id, parameter values, totals and per-subsection arrays."""
    return np.dtype([("case_id", "i8"), ("parameters", "f8", (n_paths,))] + [(c, "f8") for c in SUMMARY_COLUMNS]
                    + [(c, "f8", (n_sections,)) for c in SECTION_COLUMNS])


def _complete(rows, n_cases):
    """The rows to keep, in file order: committed (case id written), a case of the sweep, the first copy."""
    ids = rows["case_id"]
    keep = (ids >= 0) & (ids < n_cases)
    _, first = np.unique(np.where(keep, ids, -1), return_index=True)
    mask = np.zeros(ids.size, bool)
    mask[first] = True
    return rows[mask & keep]


def _salvage(path):
    """(attrs, complete rows in file order, clean) of a store no live writer holds.

    The rows are read at once, or where that fails in halves down to single rows (one row is one
    chunk with its own checksum), so a damaged store yields every row that reads. ``clean``: nothing
    was lost and the file was closed, so a resume can append to it in place. Refuses (FastrailError) a
    file whose attributes do not read: nothing says which sweep it belongs to.
    """
    import h5py

    try:
        view = _FileView(path)
    except OSError as exc:
        raise path_error("read", path, exc) from None
    try:
        try:
            f = h5py.File(view, "r")
        except Exception as exc:  # OSError mostly; h5py raises others for some garbage
            raise _damaged(path, f"HDF5 cannot open it: {str(exc).splitlines()[0]}") from None
        try:
            try:
                attrs = _attrs(f)
            except Exception as exc:
                raise _damaged(path, f"its attributes do not read: {exc}") from None
            if attrs.get("format") != _FORMAT:
                raise FastrailError(f"{path} is not a fastrail sweep store")
            if set(attrs) != set(_ATTRS):
                raise _damaged(path, f"attributes {', '.join(sorted(set(_ATTRS) - set(attrs)))} missing")
            rows, clean = _read_rows(f, attrs)
        finally:
            f.close()
        kept = _complete(rows, int(attrs["n_cases"]))
        clean = clean and kept.size == rows.size and view.flags == 0 and view.size == view.eoa
        return attrs, kept, clean
    finally:
        view.close()


def _read_rows(f, attrs):
    """(rows that read, all of them read)."""
    none = np.zeros(0, _row_dtype(len(json.loads(attrs["paths"])), 1))
    try:
        if "rows" not in f:
            return _read_columns(f, none), False
        d = f["rows"]
        n, dtype = d.shape[0], d.dtype
    except Exception:  # the root group's links or the dataset's header are lost
        return none, False
    parts = []

    def read(lo, hi):
        try:
            parts.append(d[lo:hi])
            return True
        except Exception:
            if hi - lo > 1:
                mid = (lo + hi) // 2
                read(lo, mid)
                read(mid, hi)
            return False

    fine = read(0, n)
    return (np.concatenate(parts) if parts else np.zeros(0, dtype)), fine


def _read_columns(f, none):
    """The rows of a store written before format version 2 (one dataset per column), all or ``none``."""
    try:
        ids = f["case_id"][()]
        n = ids.size
        cols = {name: f[name][:n] for name in ("parameters", *SUMMARY_COLUMNS, *SECTION_COLUMNS)}
    except Exception:
        return none
    rows = np.zeros(n, _row_dtype(cols["parameters"].shape[1], cols["section_time_s"].shape[1]))
    rows["case_id"] = ids
    for name, c in cols.items():
        rows[name] = c
    return rows


def _read_live(path):
    """(attrs, rows) of a store a live sweep writes, in HDF5's single-writer/multiple-reader mode; None
    when the writer went away meanwhile."""
    import h5py

    deadline = time.monotonic() + 30.0  # the writer holds the file alone while it opens or rebuilds it
    while True:
        try:
            f = h5py.File(path, "r", libver="latest", swmr=True)
            break
        except OSError as exc:
            if not _live_writer(path):
                return None
            if time.monotonic() > deadline:
                raise _damaged(path, f"{str(exc).splitlines()[0]}, while a sweep writes it") from None
            time.sleep(0.05)
    with f:
        attrs = _attrs(f)
        if attrs.get("format") != _FORMAT:
            raise FastrailError(f"{path} is not a fastrail sweep store")
        rows = f["rows"][()]
    return attrs, _complete(rows, int(attrs["n_cases"]))


def _read_store(path):
    """(attrs, complete rows) of a store, written now or not."""
    if _live_writer(path):
        got = _read_live(path)
        if got is not None:
            return got
    try:
        return _salvage(path)[:2]
    except FastrailError:
        if _live_writer(path):  # a sweep started (and is rebuilding the file) while we read
            got = _read_live(path)
            if got is not None:
                return got
        raise


def _new_file(path, attrs, dtype):
    import h5py

    f = h5py.File(path, "w", libver="latest")
    # fixed-length strings: a variable-length one lives in HDF5's global heap, which has no checksum --
    # zeros where a truncated file ends make its reader loop for ever
    for k in _ATTRS:
        f.attrs[k] = np.bytes_(attrs[k].encode()) if isinstance(attrs[k], str) else attrs[k]
    f.attrs["format_version"] = _FORMAT_VERSION
    fill = np.zeros((), dtype)
    for name in dtype.names[1:]:
        fill[name] = np.nan
    fill["case_id"] = -1  # a row whose id is not written is not committed
    # one row per chunk, each with a Fletcher-32 checksum: a row is written once and never rewritten,
    # and a damaged one reads as an error, never as numbers
    d = f.create_dataset("rows", shape=(0,), maxshape=(None,), dtype=dtype, chunks=(1,), fletcher32=True,
                         fillvalue=fill)
    d.attrs["units"] = json.dumps(_UNITS)
    return f


def _append(f, rows):
    d = f["rows"]
    n0 = d.shape[0]
    d.resize(n0 + rows.size, axis=0)
    d[n0:] = rows
    f.flush()


class _Store:
    """The HDF5 store: one row per finished case (the ``rows`` dataset), appended and flushed as cases
    finish.

    One writer per store (:class:`_WriterLock`, held from open to close). Written in HDF5's
    single-writer/multiple-reader mode, so readers see every flushed row while it runs and a killed
    sweep leaves every row it had flushed. Resuming a store no writer holds reads it without HDF5's
    retry loops (:func:`_salvage`); a store that was not closed cleanly -- killed, truncated, a garbage
    tail, a half-written batch -- is rebuilt from its complete rows in ``<store>.recover.tmp`` and moved
    in place with ``os.replace``; the temporary file is removed on every path.
    """

    def __init__(self, path, spec_text, spec_hash, cases, n_sections, resume):
        self.path = os.fspath(path)
        self.f = None
        if os.path.isdir(self.path):
            raise FastrailError(f"cannot write {self.path}: it is a directory")
        folder = os.path.dirname(os.path.abspath(self.path))
        if not os.path.isdir(folder):
            raise FastrailError(f"cannot write {self.path}: the folder {folder} does not exist")
        if os.path.exists(self.path) and not resume:
            raise FastrailError(f"{self.path} exists; pass resume=True (--resume) to continue it, or another store")
        self.dtype = _row_dtype(len(cases[0]), n_sections)
        self.lock = _WriterLock(self.path).acquire()
        self.tmp = self.path + ".recover.tmp"
        try:
            _unlink(self.tmp)  # a recovery killed outright (SIGKILL) left it; we hold the lock
            attrs = {"format": _FORMAT, "spec": spec_text, "spec_hash": spec_hash,
                     "paths": json.dumps(list(cases[0])), "n_cases": len(cases)}
            rows, clean = np.zeros(0, self.dtype), False
            if os.path.exists(self.path):
                found, rows, clean = _salvage(self.path)
                if found["spec_hash"] != spec_hash:
                    raise FastrailError(
                        f"{self.path} belongs to a different sweep (another vehicle, line, grid or settings); "
                        "refusing to mix them -- use another store or the original spec")
            self.f = self._open() if clean else None
            if self.f is None:
                self._replace(attrs, rows)
                self.f = self._open()
            if self.f is None:
                raise FastrailError(f"cannot open {self.path} for writing: a reader holds it")
            self.f.swmr_mode = True
            self.done = set(int(i) for i in rows["case_id"])
        except BaseException as exc:
            self.close()
            if isinstance(exc, OSError):
                raise path_error("write", self.path, exc, self.tmp) from None
            raise

    def _open(self):
        """The store opened for appending, or None when it cannot be (a reader holding it for long)."""
        import h5py

        deadline = time.monotonic() + 5.0  # a reader may hold HDF5's file lock for a moment
        while True:
            try:
                return h5py.File(self.path, "a", libver="latest")
            except OSError:
                if time.monotonic() > deadline:
                    return None
                time.sleep(0.05)

    def _replace(self, attrs, rows):
        """A new file in the temporary place, the complete rows in it, moved in place at once."""
        try:
            with _new_file(self.tmp, attrs, self.dtype) as f:
                if rows.size:
                    _append(f, rows.astype(self.dtype))
            os.replace(self.tmp, self.path)
        finally:
            _unlink(self.tmp)

    def append(self, rows):
        """Write finished cases: (case id, parameter values, summary)."""
        if not rows:
            return
        out = np.zeros(len(rows), self.dtype)
        out["case_id"] = [r[0] for r in rows]
        out["parameters"] = [r[1] for r in rows]
        for name in (*SUMMARY_COLUMNS, *SECTION_COLUMNS):
            out[name] = [r[2][name] for r in rows]
        try:
            _append(self.f, out)
        except OSError as exc:  # a full disk, a vanished folder ...
            raise path_error("write", self.path, exc) from None
        self.done.update(r[0] for r in rows)

    def close(self):
        try:
            if self.f is not None:
                self.f.close()
                self.f = None
        finally:
            _unlink(self.tmp)
            self.lock.release()


def read_sweep(path, as_frame=False):
    """The finished cases of a sweep store, one row per case in case order.

    Returns a numpy structured array (``case_id``, every parameter path, the totals; the fuel
    columns are NaN for a simple vehicle, whose cost is ``energy_kwh``); with ``as_frame=True`` a
    pandas DataFrame (needs pandas). The per-subsection arrays are fields of the file's ``rows``
    dataset (``section_fuel_l`` ...) for whoever needs them. Works while a sweep writes the store
    (every row flushed so far) and on one a killed sweep left (every complete row).

    Parameters
    ----------
    path : str or path
        The sweep store (HDF5) written by :func:`sweep`.
    as_frame : bool
        Return a pandas DataFrame instead of a numpy structured array.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FastrailError(f"no such file: {path}")
    if os.path.isdir(path):
        raise FastrailError(f"cannot read {path}: it is a directory")
    attrs, rows = _read_store(path)
    paths = json.loads(attrs["paths"])
    rows = rows[np.argsort(rows["case_id"], kind="stable")]
    dtype = [("case_id", "i8")] + [(p, "f8") for p in paths] + [(c, "f8") for c in SUMMARY_COLUMNS]
    table = np.zeros(rows.size, dtype=dtype)
    table["case_id"] = rows["case_id"]
    for j, p in enumerate(paths):
        table[p] = rows["parameters"][:, j]
    for c in SUMMARY_COLUMNS:
        table[c] = rows[c]
    if as_frame:
        try:
            import pandas as pd
        except ImportError:
            raise FastrailError("as_frame=True needs pandas (pip install pandas)") from None
        return pd.DataFrame(table)
    return table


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


def sweep(vehicle, track, grid, store="sweep.h5", n_jobs=2, backend="loky", resume=True, reserve=0.10,
          optimise_braking=False, settings=None, batch_size=None, progress=None, dask_scheduler=None,
          dask_local=None):
    """Run every case of ``grid`` (whole-journey optimisations) into the HDF5 ``store``.

    Parameters
    ----------
    vehicle, track : name, path or object
        The base vehicle and line.
    grid : dict or list
        Parameter path -> list of values (cartesian product), or a list of explicit cases. Paths:
        ``reserve``, ``optimise_braking``, ``track.dwell_s``, ``track.speed_limit_factor`` and any
        numeric vehicle field, e.g. ``vehicle.mass_kg``, ``vehicle.engine.aux_const_w`` (or its
        unique short form ``vehicle.aux_const_w``), ``vehicle.battery.capacity_wh``.
    store : str
        The HDF5 file; rows are written as cases finish.
    n_jobs : int
        Workers (joblib): 1 to 4096, or -1 for one per CPU.
    backend : str
        "loky" (local processes) or "dask" (with ``dask_scheduler`` or ``dask_local``).
    resume : bool
        Continue an existing store of the same sweep, skipping finished cases.
    reserve, optimise_braking : float, bool
        Defaults for cases whose paths do not set them (reserve as a fraction [-]).
    settings : SearchSettings, optional
        Tolerances of the searches (default ``SearchSettings()``).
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
            build_case(vehicle, track, case, base)
        except FastrailError as exc:
            raise FastrailError(f"case {i} {case}: {exc}") from None
    if backend not in ("loky", "dask"):
        raise FastrailError(f"backend must be 'loky' or 'dask', got {backend!r}")
    n_jobs = val.jobs("n_jobs", n_jobs, 4096)
    spec_text, spec_hash = _spec_json(vehicle, track, cases, base, settings)
    with _TerminateCleanly():
        return _run(vehicle, track, cases, base, settings, store, spec_text, spec_hash, n_jobs, backend, resume,
                    batch_size, progress, dask_scheduler, dask_local)


def _run(vehicle, track, cases, base, settings, store, spec_text, spec_hash, n_jobs, backend, resume, batch_size,
         progress, dask_scheduler, dask_local):
    from tqdm import tqdm

    st = _Store(store, spec_text, spec_hash, cases, len(track.sections), resume)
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
        params = {i: [float(_plain(c[p])) for p in cases[0]] for i, c in todo}
        ctx = parallel_config(backend="dask") if backend == "dask" else parallel_config(backend="loky")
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
    """A sweep spec TOML: top-level vehicle, track, optional reserve / optimise_braking, [grid]."""
    from ..io.toml import load_toml

    doc = load_toml(path)
    val.known_keys(str(path), doc, {"vehicle", "track", "reserve", "optimise_braking", "grid", "store", "description"})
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
            "grid": doc["grid"], "store": doc.get("store")}


