"""A first run on an empty JIT cache: independent runs of different kernel families compile at once.

Most of a first run is compiling each vehicle family's step loop and searches (~30-40 s a family
here), and Numba compiles in one thread of a process at a time. Runs that need different families
(the diesel's and the hybrid's tables of ``fastrail paper``, the vehicles of ``fastrail compare``) then
go to two worker processes, one family's compile on each core, and their results come back pickled:
the runs are deterministic, so they are the same as one after the other. On a warm cache they run
one after the other in this process, because starting workers that import fastrail and load the
kernels costs more than they save. ``kernels._jit`` keeps the shared cache sound while two
processes write it.
"""


def in_two_processes(jobs):
    """Whether a :class:`FirstRun` uses two worker processes: with two or more workers, on a cache
    that holds no compiled kernel yet. (A cache that holds some kernels, say the diesel's after a
    ``fastrail optimise``, runs here and compiles the rest one after the other.)"""
    from ..kernels import cache_is_cold

    return jobs >= 2 and cache_is_cold()


def _step_loop_of(vehicle, track):
    from ..solve.api import evaluate_section

    evaluate_section(vehicle, track, 0, 1.0)


def _family(vehicle):
    from ..kernels.pack import pack_vehicle

    return type(pack_vehicle(vehicle.planning_vehicle()))


def _each(fn, vehicles, args):
    return [fn(vehicle, *args) for vehicle in vehicles]


class FirstRun:
    """Two worker processes for the independent runs of one command, or none (``split``; None:
    :func:`in_two_processes`, asked before anything runs: the first run puts kernels into the cache).
    Functions and arguments given to it must pickle (module-level functions)."""

    def __init__(self, jobs, split=None):
        self.split = in_two_processes(jobs) if split is None else bool(split)
        self._early = []

    @property
    def compiling(self):
        """How many step loops started by :meth:`compile_step_loops` are not yet waited for."""
        return len(self._early)

    def _pool(self):
        # joblib's own loky pool, the one ``Parallel(backend="loky")`` reuses (a pool of loky's
        # own next to it would be taken over by joblib, which then misses its bookkeeping)
        from joblib.executor import get_memmapping_executor

        return get_memmapping_executor(2)

    def compile_step_loops(self, vehicles, track, here=()):
        """In two processes: the workers start compiling these vehicles' step loops (one per kernel
        family, none for the families of the vehicles ``here``, which this process compiles) now,
        while this process does what must come first (a timetable's run)."""
        if not self.split:
            return
        seen = {_family(v) for v in here}
        for vehicle in vehicles:
            family = _family(vehicle)
            if family not in seen:
                seen.add(family)
                self._early.append(self._pool().submit(_step_loop_of, vehicle, track))

    def map(self, fn, arg_tuples):
        """``[fn(*args) for args in arg_tuples]``, in the two workers at once when split."""
        arg_tuples = list(arg_tuples)
        if not self.split:
            return [fn(*args) for args in arg_tuples]
        pool = self._pool()
        try:
            futures = [pool.submit(fn, *args) for args in arg_tuples]
            results = [f.result() for f in futures]
        except BaseException:
            # an error or Ctrl-C here: the workers stop now, not when their runs end
            pool.shutdown(wait=False, kill_workers=True)
            raise
        self.close()
        return results

    def close(self):
        """Wait for the step loops started by :meth:`compile_step_loops` (they only compile: a
        vehicle whose first subsection cannot run fails in its own run, with its own error)."""
        for f in self._early:
            f.exception()
        self._early = []

    def __enter__(self):
        return self

    def __exit__(self, kind, error, trace):
        if kind is None:
            self.close()
        elif self._early:
            # the command failed or was interrupted: the compiles it started stop now, not when done
            self._pool().shutdown(wait=False, kill_workers=True)
            self._early = []
        return False

    def map_vehicles(self, fn, vehicles, *args):
        """``[fn(vehicle, *args) for vehicle in vehicles]``; when split, one task per kernel family:
        the vehicles of one family run one after the other in one worker, so that no two workers
        compile the same family's searches at once."""
        if not self.split:
            return _each(fn, vehicles, args)
        groups = {}
        for i, vehicle in enumerate(vehicles):
            groups.setdefault(_family(vehicle), []).append(i)
        parts = self.map(_each, [(fn, [vehicles[i] for i in idx], args) for idx in groups.values()])
        out = [None] * len(vehicles)
        for idx, part in zip(groups.values(), parts):
            for i, result in zip(idx, part):
                out[i] = result
        return out

