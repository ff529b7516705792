"""Exceptions raised by fastrail.

Every error a user can provoke with bad input is a :class:`FastrailError` (a ``ValueError``), whose
message names the offending field and the allowed range. The command line prints such errors as one
line, without a traceback.
"""


class FastrailError(ValueError):
    """Bad input or an impossible request (names the field and the allowed range)."""


class InfeasibleError(FastrailError):
    """A requested running time or manoeuvre that the vehicle cannot achieve."""


class SimulationError(RuntimeError):
    """A simulation that did not reach its stop (step cap, stall): a bug or a pathological input."""


def path_error(action, path, exc, tmp=None):
    """A one-line :class:`FastrailError` for an ``OSError`` on a user's path (``action``: "read", "write").

    h5py's messages name whatever file it had open -- a hidden temporary one (``tmp``) is replaced
    by the user's ``path``.
    """
    import os

    reason = exc.strerror or (os.strerror(exc.errno) if exc.errno else str(exc))
    if tmp:
        reason = reason.replace(os.fspath(tmp), os.fspath(path))
    return FastrailError(f"cannot {action} {path}: {reason}")
