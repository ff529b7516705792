"""Input checks that name the field and the allowed range."""

import math
import numbers

import numpy as np

from .errors import FastrailError


def number(name, value, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False):
    """Return ``value`` as a float after checking it is finite and within [lo, hi] (or open ends).

    Only numbers are numbers: a string (``"100"``), a bool or any other type is refused, not converted.
    """
    if not _is_number(value):
        raise FastrailError(f"{name} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise FastrailError(f"{name} must be finite, got {x}")
    below = x <= lo if lo_open else x < lo
    above = x >= hi if hi_open else x > hi
    if below or above:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise FastrailError(f"{name} = {x:g} is outside the allowed range {left}{lo:g}, {hi:g}{right}")
    return x


def _is_number(value):
    if type(value) is float or type(value) is int:  # the common case, before the slower ABC check
        return True
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def positive(name, value):
    return number(name, value, 0.0, math.inf, lo_open=True)


def integer(name, value, lo, hi=10**9):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise FastrailError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    if not lo <= value <= hi:
        raise FastrailError(f"{name} = {value} is outside the allowed range [{lo}, {hi}]")
    return int(value)


def jobs(name, value, hi=1024):
    """A worker count: -1 (one per item: subsection or CPU, as the caller documents) or 1 .. ``hi``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise FastrailError(f"{name} must be -1 or a whole number in [1, {hi}], got {value!r}")
    if not (value == -1 or 1 <= value <= hi):
        raise FastrailError(f"{name} = {value} is outside the allowed range: -1 or [1, {hi}]")
    return int(value)


def array(name, values, lo=-math.inf, hi=math.inf, lo_open=False, min_len=1, increasing=False,
          non_increasing=False):
    """A 1-D float array, every entry checked like :func:`number`, optionally strictly increasing."""
    if isinstance(values, (str, bytes)):
        raise FastrailError(f"{name} must be a list of numbers, got {values!r}")
    if isinstance(values, np.ndarray):
        if values.dtype.kind not in "iuf":
            raise FastrailError(f"{name} must be a list of numbers, got {values!r}")
    elif isinstance(values, (list, tuple)):
        for i, x in enumerate(values):
            if not _is_number(x):
                raise FastrailError(f"{name}[{i}] must be a number, got {x!r}")
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise FastrailError(f"{name} must be a list of numbers, got {values!r}") from None
    if arr.ndim != 1 or arr.size < min_len:
        raise FastrailError(f"{name} must be a list of at least {min_len} numbers, got {values!r}")
    for i, x in enumerate(arr):
        number(f"{name}[{i}]", x, lo, hi, lo_open=lo_open)
    if increasing and np.any(np.diff(arr) <= 0.0):
        i = int(np.argmax(np.diff(arr) <= 0.0))
        raise FastrailError(
            f"{name} must be strictly increasing, but {name}[{i + 1}] = {arr[i + 1]:g} "
            f"follows {name}[{i}] = {arr[i]:g}"
        )
    if non_increasing and np.any(np.diff(arr) > 0.0):
        i = int(np.argmax(np.diff(arr) > 0.0))
        raise FastrailError(
            f"{name} must not increase, but {name}[{i + 1}] = {arr[i + 1]:g} "
            f"follows {name}[{i}] = {arr[i]:g}"
        )
    return arr


def same_length(name_a, a, name_b, b):
    if len(a) != len(b):
        raise FastrailError(f"{name_a} and {name_b} must have the same length ({len(a)} != {len(b)})")


def known_keys(where, given, allowed):
    """Refuse keys of a TOML table (or keyword dict) that are not in ``allowed``."""
    unknown = sorted(set(given) - set(allowed))
    if unknown:
        raise FastrailError(
            f"unknown key(s) {', '.join(unknown)} in {where}; valid keys: {', '.join(sorted(allowed))}"
        )
