"""The sweep's HDF5 store: one row per finished case, one writer at a time, damage recovered.

One writer per store is enforced by a lock file beside it (``<store>.lock``, ``fcntl.flock`` held for
the whole sweep, naming pid, host and start time; a killed writer's lock is released by the OS).
Rows are written once, one per chunk with a Fletcher-32 checksum, so a store truncated anywhere or
with a garbage tail gives back every complete row; resuming a damaged store rebuilds it in
``<store>.recover.tmp`` (removed on every path) and moves it into place. Readers (:func:`read_sweep`)
work while a sweep writes.
"""

import io
import json
import os
import socket
import time

import numpy as np

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: the lock falls back to an exclusive create
    fcntl = None

from ..errors import FastrailError, path_error

_FORMAT = "fastrail-sweep"
SUMMARY_COLUMNS = ("fuel_l", "energy_kwh", "time_s", "fuel_time_optimal_l", "time_time_optimal_s", "saving_pct",
                   "distance_m")
SECTION_COLUMNS = ("section_fuel_l", "section_time_s", "section_p_va", "section_x", "section_q")
_UNITS = {"fuel_l": "l", "energy_kwh": "kWh", "time_s": "s", "fuel_time_optimal_l": "l",
          "time_time_optimal_s": "s", "saving_pct": "%", "distance_m": "m", "section_fuel_l": "l",
          "section_time_s": "s", "section_p_va": "1", "section_x": "1", "section_q": "1"}




def plain(x):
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


class Store:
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


