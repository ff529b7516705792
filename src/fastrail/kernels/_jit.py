"""The one place that sets the JIT options of every compiled kernel.

``cache=True`` so a new process (a joblib worker, the next run) loads machine code from disk
instead of compiling; ``fastmath`` stays off so that fuel totals are bit-for-bit reproducible.
``nogil`` so that the subsections of a journey and the cases of a sweep run on threads
(``solve.sections.run_parallel``, ``studies.sweep``): a compiled search holds no Python object.
``FASTRAIL_BOUNDSCHECK=1`` in the environment compiles every kernel with bounds checking (a
safety test mode).

Numba's cache checks only the timestamp of the file that defines a function, not of the helpers it
inlines from other files, so a changed helper could be served stale from the cache. The cache
therefore lives in a folder named after a hash of all kernel sources and these options.
"""

import hashlib
import os
from pathlib import Path

import numba

BOUNDSCHECK = os.environ.get("FASTRAIL_BOUNDSCHECK", "0") == "1"


def _kernel_source_hash():
    here = Path(__file__).parent
    h = hashlib.sha256()
    for path in sorted(here.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    h.update(f"{numba.__version__} boundscheck={BOUNDSCHECK}".encode())
    return h.hexdigest()[:16]


def _cache_dir():
    base = os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME") or "~/.cache"
    return os.path.join(os.path.expanduser(base), "fastrail-numba", _kernel_source_hash())


CACHE_DIR = _cache_dir()
numba.config.CACHE_DIR = CACHE_DIR
CACHE_SAVE_LOCK = os.path.join(CACHE_DIR, "save.lock")  # held while a process writes a kernel (below)


def cache_is_cold():
    """True while no kernel of these sources is compiled on disk yet: the next run compiles."""
    return not (os.path.isdir(CACHE_DIR) and any(Path(CACHE_DIR).rglob("*.nbi")))

def _lock_cache_writes():
    """One process at a time writes a kernel to the cache.

    Numba saves a compiled kernel by reading its function's index, taking the first free data file name
    and writing both, with no lock: two processes that finish compiling two specialisations of one
    function at the same moment (two vehicle families, ``studies.paper_runs``, loky or Dask workers on
    one cache) can write both under one name, and the index then points one signature at the other's
    machine code. An exclusive lock on a file of the cache folder around each save closes that window;
    loading needs none (index and data are replaced atomically). Without ``fcntl`` (Windows) or with a
    Numba whose cache class has changed, saves stay as Numba makes them."""
    try:
        import fcntl

        from numba.core.caching import IndexDataCacheFile
    except ImportError:
        return
    save = getattr(IndexDataCacheFile, "save", None)
    if save is None or getattr(save, "fastrail_locked", False):
        return

    def locked_save(self, key, data):
        os.makedirs(CACHE_DIR, exist_ok=True)
        with open(CACHE_SAVE_LOCK, "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            try:
                return save(self, key, data)
            finally:
                fcntl.flock(lock, fcntl.LOCK_UN)

    locked_save.fastrail_locked = True
    IndexDataCacheFile.save = locked_save


_lock_cache_writes()

jit = numba.njit(cache=True, fastmath=False, error_model="numpy", boundscheck=BOUNDSCHECK, nogil=True)

# The larger branchy helpers of every step (kernels.powertrain: shift, pump_point, the hybrid's split)
# and the braking-curve helpers (kernels.braking, kernels.coasting: as plain functions the curve and eco
# journeys were 1.1-1.7x slower): copied into their caller at the Numba IR level. Every other helper is
# a plain ``jit`` function, linked into its caller and inlined there by LLVM, and compiled once
# instead of once per call site. Copying all of them made the step loop's IR so long that its SSA
# reconstruction, typing and lowering took most of a first run (cold bench_interface: 234 s, now
# 128 s) at the same ns per step; copying none was 92 s but ~10 % slower steps (diesel, hybrid).
# Also copied: the private search steps of kernels.search that only call the step loop -- every compiled
# function that calls it links a copy of the step loop and emits its machine code again (~0.6 s each).
jit_inline = numba.njit(cache=True, fastmath=False, error_model="numpy", boundscheck=BOUNDSCHECK, nogil=True,
                        inline="always")
